"""Metrics and plots of the interact experiment, from the recorded series and the monitor's
records.

- detection_latency_s: from the first contact (the contact force on the person first above
  `contact_threshold`, recorded every `contact_record_period`) to the replan (the finish time
  of the goal the monitor interrupted for a deviation).
- detected_by: which of the monitor's detectors saw the contact ("torque residual", "|e| k
  scale" (the paper's), or both), from the interrupted goal's message.
- peak_contact_force_n: the largest |contact force| on the person over the run (plant-step
  samples: the first impact included; target: ISO/TS 15066's quasi-static limit, hand).
- quasi_static_peak_force_n: the largest 50 ms mean of |contact force| (the push the
  torque-limited feedback sustains; target: the standard's quasi-static limit).
- contact_force_after_release_n: |contact force| at `release_delay` after the replan;
  release_force_fraction: that over the quasi-static peak.
- resumed: the plan was resumed (by the tap rule) after the interruption.
- completed: the plan is done.
- max_feedback_torque_ratio: max over time and the moving arm's joints of |feedback torque|
  / torque limit (the impedance loop clamps it: <= 1).
"""

import math
from pathlib import Path

import numpy as np

from r2_drake.experiments.interact_params import LOAD_CELL
from r2_drake.io import plots
from r2_drake.io.summary import Metric

DETECTORS = ("torque residual", "|e| k scale")  # as the monitor's goal messages name them


def _replans(status) -> list:
    return sorted((g for g in status.goals
                   if g.state == "interrupted" and g.message.startswith("deviation")),
                  key=lambda g: g.finished)


def replan_time(status) -> float:
    """Time (s) of the first deviation replan (nan: none)."""
    replans = _replans(status)
    return replans[0].finished if replans else math.nan


def detected_by(status) -> str:
    """The detectors named in the first replan's message, "+"-joined ("": no replan)."""
    replans = _replans(status)
    return "+".join(d for d in DETECTORS if replans and d in replans[0].message)


def _arm_columns(names, arm: str) -> list[int]:
    return [i for i, n in enumerate(names) if n.startswith(arm + "/")]


def feedback_ratio(harness, arm: str) -> float:
    feedback, limit = harness.series("feedback_torque"), harness.series("torque_limit")
    columns = _arm_columns(feedback.names, arm)
    f, lim = np.abs(feedback.values[:, columns]), limit.values[:, columns]
    return float(np.max(f / np.where(lim > 0, lim, np.inf), initial=0.0))


def metrics(harness, params, status, supervisor) -> dict:
    force = harness.series("truth_obstacle_contact_force")
    norm = force.column("norm")
    touching = np.flatnonzero(norm > params.contact_threshold)
    first_contact = float(force.t[touching[0]]) if touching.size else math.nan
    t_replan = replan_time(status)
    after = float(np.interp(t_replan + params.release_delay, force.t, norm)) \
        if math.isfinite(t_replan) else math.nan
    peak = float(norm.max(initial=0.0))
    n = max(1, round(0.05 / params.contact_record_period))
    quasi_static = float(np.convolve(norm, np.ones(n) / n, mode="same").max(initial=0.0))
    plan = status.plan(supervisor.plan_id) if supervisor.plan_id else None
    resumed = bool(plan is not None and plan.resumed > 0 and math.isfinite(
        supervisor.resume_time))
    completed = bool(plan is not None and plan.state == "done")
    fraction = after / quasi_static if quasi_static > 0 else math.nan
    return {
        "detection_latency_s": Metric.at_most(t_replan - first_contact,
                                              params.detection_latency_target, "s"),
        "detected_by": Metric(detected_by(status)),
        "peak_contact_force_n": Metric.at_most(peak, params.peak_contact_force_target, "N"),
        "quasi_static_peak_force_n": Metric.at_most(
            quasi_static, params.quasi_static_force_target, "N"),
        "contact_force_after_release_n": Metric(after, "N"),
        "release_force_fraction": Metric.at_most(
            fraction, params.release_force_fraction_target, "of q-s peak"),
        "resumed": Metric(resumed, "", "== True", resumed),
        "completed": Metric(completed, "", "== True", completed),
        "max_feedback_torque_ratio": Metric.at_most(
            feedback_ratio(harness, params.arm), params.max_feedback_torque_ratio_target),
        "real_time_factor": Metric(harness.real_time_factor),
        "sim_time_s": Metric(harness.time, "s"),
        "first_contact_s": Metric(first_contact, "s"),
        "replan_s": Metric(t_replan, "s"),
        "resume_s": Metric(supervisor.resume_time, "s"),
        "tap_rule_peak_impulse_ns": Metric(supervisor.rule.peak_impulse, "N s"),
    }


def write_plots(harness, params, out: Path, t_replan: float) -> dict[str, Path]:
    """Tracking error, feedback torque / limit and gains of the arm; contact force on the
    person with the replan marked; the forearm load cell's force."""
    measured, command = harness.series("position_measured"), harness.series("position_command")
    columns = _arm_columns(measured.names, params.arm)
    names = [measured.names[i] for i in columns]
    error = command.values[:, [command.names.index(n) for n in names]] - \
        measured.values[:, columns]
    feedback, limit = harness.series("feedback_torque"), harness.series("torque_limit")
    stiffness, damping = harness.series("stiffness"), harness.series("damping")
    force = harness.series("truth_obstacle_contact_force")
    cell = harness.series("load_cell_wrench")
    forces = [cell.names.index(f"{LOAD_CELL[params.arm]}/{axis}")
              for axis in ("fx", "fy", "fz")]
    files = {
        "tracking_error": plots.plot_tracking_error(
            out / "tracking_error.png", measured.t, error, names),
        "feedback_torque": plots.plot_torque_against_limit(
            out / "feedback_torque.png", feedback.t, feedback.values[:, columns],
            limit.values[:, columns], names),
        "gains": plots.plot_gains(out / "gains.png", stiffness.t, stiffness.values[:, columns],
                                  damping.values[:, columns], names),
        "contact_force": plots.plot_contact_force(
            out / "contact_force.png", force.t, force.values, list(force.names),
            title=f"Contact force on the person's forearm (replan at {t_replan:.3f} s)"),
        "load_cell": plots.plot_series(
            out / "load_cell.png", cell.t, cell.values[:, forces], [cell.names[i] for i in forces],
            ylabel="force [N]", title="Forearm load cell force (sensor frame)"),
    }
    return files
