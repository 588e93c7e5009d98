"""The climb's analysis: metrics (summary.json) and plots. The grasp errors and reaches are
the plant's truth at the script's recorded instants (`truth_plant_state`, every RoboDyn
period): the tip against the rail's grasp frame when the jaws begin to close, and the tip's
travel over the step."""

import numpy as np

from r2_drake.experiments import report as common
from r2_drake.experiments import safety_counts
from r2_drake.experiments.climb_params import LEGS
from r2_drake.experiments.experiment import Analysis
from r2_drake.experiments.harness import RECORDED
from r2_drake.io import plots
from r2_drake.io.summary import Metric


def true_tip(harness, tip: str, t: float) -> np.ndarray:
    """The world position of `tip` [m] in the recorded plant state nearest time `t`."""
    ((_, context),) = common.recorded_truth(harness, [t])
    frame = harness.station.plant.GetFrameByName(tip, harness.station.side.r2)
    return frame.CalcPoseInWorld(context).translation()


def step_figures(harness, climb) -> list[tuple[float, float]]:
    """(grasp error, reach) [m] of every step that reached its grasp (nan: not reached)."""
    figures = []
    for step in climb.steps:
        if not np.isfinite(step.t_grasp):
            figures.append((np.nan, np.nan))
            continue
        tip = climb.tip(step.leg)
        at_grasp = true_tip(harness, tip, step.t_grasp)
        rail = harness.world.grasp_target_pose(step.rail).translation()
        figures.append((float(np.linalg.norm(at_grasp - rail)),
                        float(np.linalg.norm(at_grasp - true_tip(harness, tip, step.t_start)))))
    return figures


def upper_body_error(harness, climb) -> float:
    """rad, the largest |link angle - command| of every joint but the legs' over the run, by
    the truth (nan for a robot without an upper body)."""
    plant, _ = harness.world.ground_truth()
    r2 = harness.station.side.r2
    command = harness.series("position_command")
    joints = [n for n in command.names if not n.startswith(LEGS)]
    if not joints:
        return float("nan")
    columns = []
    for name in joints:
        parts = [name + "/motor", name + "/spring"] if plant.HasJointNamed(name + "/motor", r2) \
            else [name]
        columns.append([plant.GetJointByName(part, r2).position_start() for part in parts])
    state = harness.series("truth_plant_state")
    n = min(len(state.t), len(command.t))
    links = np.column_stack([state.values[:n, c].sum(axis=1) for c in columns])
    commands = command.values[:n, [command.names.index(j) for j in joints]]
    return float(np.abs(links - commands).max())


def robot_mass(harness) -> float:
    """kg, R2 with its payload (the plant's)."""
    plant, context = harness.world.ground_truth()
    return float(plant.CalcTotalMass(context, [harness.station.side.r2]))


def metrics(harness, climb) -> dict:
    p = climb.params
    step, step_time, step_joint = common.max_torque_command_step(harness)
    figures = step_figures(harness, climb)
    completed = [f for s, f in zip(climb.steps, figures, strict=True) if s.grasped]
    errors = [error for error, _ in figures if np.isfinite(error)]
    later = [reach for _, reach in completed[1:]]
    upper = upper_body_error(harness, climb)
    return {
        "robot_mass_kg": Metric(robot_mass(harness), "kg"),
        "steps_completed": Metric.at_least(len(completed), p.steps),
        "step_reach_m": Metric([reach for _, reach in completed], "m"),
        # Judged once a step after the first has been taken.
        "min_reach_after_first_step_m": Metric.at_least(min(later), p.target_reach_m, "m")
        if later else Metric(float("nan"), "m"),
        "max_upper_body_error_rad": Metric.at_most(upper, p.target_upper_body_error_rad, "rad")
        if np.isfinite(upper) else Metric(upper, "rad"),
        "grasp_position_error_m": Metric(errors, "m"),
        "max_grasp_position_error_m": Metric.at_most(
            max(errors, default=float("nan")), p.target_grasp_error_m, "m"),
        # 1 means a limit was reached (the feedback is saturated there, by design).
        "max_feedback_torque_ratio": Metric(common.max_feedback_torque_ratio(harness)),
        # The start at rest: the springs already carry the load, nothing sags or jolts.
        "max_feedback_torque_ratio_first_s": Metric.at_most(
            common.max_feedback_torque_ratio(harness, until=1.0), p.target_start_feedback_ratio),
        # Counts a robustness campaign asserts 0 of (definitions: safety_counts).
        "feedback_limit_excesses": Metric.at_most(
            safety_counts.feedback_limit_excesses(harness), 0),
        "hardstop_crossings": Metric.at_most(safety_counts.hardstop_crossings(harness), 0),
        "nonfinite_values": Metric.at_most(safety_counts.nonfinite_values(
            harness, (*RECORDED, "torque_desired", "truth_plant_state")), 0),
        "base_switches": Metric.at_least(climb.base_switches, p.steps),
        "max_torque_command_step_nm": Metric.at_most(step, p.target_max_torque_step_nm, "N m"),
        "max_torque_command_step_at_s": Metric(step_time, "s"),
        "max_torque_command_step_joint": Metric(step_joint),
        "real_time_factor": Metric(harness.real_time_factor),
        "sim_time_s": Metric(harness.time, "s"),
    }


def analyse(harness, climb) -> Analysis:
    files = common.standard_plots(harness, harness.out, joints=("r2/left_leg", "r2/right_leg"))
    load = harness.series("load_cell_wrench")
    forces = np.stack([np.linalg.norm(
        load.values[:, [load.names.index(f"{leg}/ati/{axis}") for axis in ("fx", "fy", "fz")]],
        axis=1) for leg in LEGS], axis=1)
    files["contact_force"] = plots.plot_contact_force(
        harness.out / "contact_force.png", load.t, forces,
        [f"{leg.split('/')[1].replace('_', ' ')} foot load cell |f|" for leg in LEGS],
        title="Foot load cells (grasp and reach forces)")
    info = {"steps": [{"leg": s.leg, "rail": s.rail, "t_start": s.t_start,
                       "t_grasp": s.t_grasp, "corrections": s.corrections}
                      for s in climb.steps],
            "monitor_events": list(climb.robot.status().events)}
    return Analysis(metrics(harness, climb), files, info, climb.message)
