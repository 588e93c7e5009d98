"""Metrics and plots every experiment shares, computed from the harness' recorded series."""

from pathlib import Path

import numpy as np

from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.io import plots


def max_feedback_torque_ratio(harness: ExperimentHarness, joints=None,
                              until: float = np.inf) -> float:
    """max over time (up to `until` [s]) and joints of |feedback torque| / its limit (limits
    > 0 only)."""
    feedback, limit = harness.series("feedback_torque"), harness.series("torque_limit")
    columns = _columns(feedback.names, joints)
    rows = feedback.t <= until
    f, lim = np.abs(feedback.values[rows][:, columns]), limit.values[rows][:, columns]
    ratio = np.where(lim > 0, f / np.where(lim > 0, lim, 1.0), 0.0)
    return float(ratio.max(initial=0.0))


def max_torque_command_step(harness: ExperimentHarness, joints=None) -> tuple[float, float, str]:
    """Largest change (N m) of any joint's torque command between consecutive 5 kHz ticks,
    with the time (s) and the joint where it happened."""
    torque = harness.series("torque_desired")
    columns = _columns(torque.names, joints)
    steps = np.abs(np.diff(torque.values[:, columns], axis=0))
    if steps.size == 0:
        return 0.0, float("nan"), ""
    tick, column = np.unravel_index(np.argmax(steps), steps.shape)
    return float(steps[tick, column]), float(torque.t[tick + 1]), torque.names[columns[column]]


def tracking_error(harness: ExperimentHarness):
    """(t, command - measured, names) over the series-elastic joints."""
    measured, command = harness.series("position_measured"), harness.series("position_command")
    columns = [command.names.index(n) for n in measured.names]
    return measured.t, command.values[:, columns] - measured.values, measured.names


def standard_plots(harness: ExperimentHarness, out: Path, joints=None) -> dict[str, Path]:
    """Tracking error, feedback torque against its limit, and gains blending."""
    t, error, names = tracking_error(harness)
    columns = _columns(names, joints)
    names = [names[i] for i in columns]
    feedback, limit = harness.series("feedback_torque"), harness.series("torque_limit")
    stiffness, damping = harness.series("stiffness"), harness.series("damping")
    return {
        "tracking_error": plots.plot_tracking_error(
            out / "tracking_error.png", t, error[:, columns], names),
        "feedback_torque": plots.plot_torque_against_limit(
            out / "feedback_torque.png", feedback.t, feedback.values[:, columns],
            limit.values[:, columns], names),
        "gains": plots.plot_gains(
            out / "gains.png", stiffness.t, stiffness.values[:, columns],
            damping.values[:, columns], names),
    }


def recorded_truth(harness: ExperimentHarness, times):
    """For each of `times`, (the row of the recorded `truth_plant_state` nearest it, a plant
    context holding that state): the truth at the script's instants, for the analyses. The
    one context is reset at every step: use it before the next."""
    series = harness.series("truth_plant_state")
    plant, _ = harness.world.ground_truth()
    context = plant.CreateDefaultContext()
    for t in times:
        row = int(np.argmin(np.abs(series.t - t)))
        plant.SetPositionsAndVelocities(context, series.values[row])
        yield row, context


def _columns(names, joints) -> list[int]:
    if joints is None:
        return list(range(len(names)))
    return [i for i, n in enumerate(names) if n.startswith(tuple(joints))]
