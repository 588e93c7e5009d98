"""What the draw experiment measures: the plant's truth at each of the script's RoboDyn
periods (`truth_plant_state`, `truth_pen_contact_force`), against its targets.

Path error: the pen tip's position projected on the board plane (face frame x, y) against the
rectangle's outline: at each sample, the distance from the projected tip to the nearest
point of the closed polyline of the four corners.

Stop force (the "a person could stop it" figure). A static force F at the pen tip, in the
board plane, is felt by the drawing leg's joints as tau = J^T F (J the translational Jacobian
of the tip, in the world frame, over the leg's link joints). RoboDyn's feedforward and gravity
torques do not react to F; only the impedance feedback does, and it is clipped at
tau_lim_i per joint. The leg therefore holds F iff |(J^T F)_i| <= tau_lim_i for every joint
i: a polygon P of in-plane forces (an intersection of slabs). In direction u the largest held
force is F(u) = min_i tau_lim_i / |(J^T u)_i|.

    stop_force           = max over path samples of  max over u of F(u)   (P's farthest vertex)
    stop_force_weakest   = min over path samples of  min over u of F(u)   (P's inscribed radius)

A person pushing the pen along the board harder than `stop_force`, in any direction and
anywhere on the path, overpowers the feedback (and the TrajectoryMonitor's deviation check,
|e| k > tau_lim, fires at the same point and releases the trajectory); in the leg's weakest
direction `stop_force_weakest` suffices. The bound ignores the feedback torque already spent
on tracking and pressing (it shifts P by a few N) and the board's friction.
"""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from r2_drake.experiments.experiment import Analysis
from r2_drake.experiments.report import recorded_truth
from r2_drake.io.plots import (
    plot_contact_force,
    plot_gains,
    plot_series,
    plot_torque_against_limit,
    plot_tracking_error,
)
from r2_drake.io.summary import Metric
from r2_drake.model.pen import PEN_TIP_FRAME


@dataclasses.dataclass(frozen=True)
class PenSamples:
    """The truth at the script's periods, one row per RoboDyn period."""

    t: np.ndarray  # s, (T,)
    q: np.ndarray  # plant positions, (T, nq)
    tip: np.ndarray  # m, pen tip in the board face frame (x, y, z), (T, 3)
    force: np.ndarray  # N, board on pen in the face frame (x, y, z = normal), (T, 3)
    phase: np.ndarray  # 0 approach, 1 drawing (a lap running), 2 lift / done, (T,)


def rectangle_corners(center, size) -> np.ndarray:
    """(4, 2) corners in the face frame, counter-clockwise seen from the board's front."""
    (cx, cy), (a, b) = center, size
    return np.array([[cx - a / 2, cy - b / 2], [cx + a / 2, cy - b / 2],
                     [cx + a / 2, cy + b / 2], [cx - a / 2, cy + b / 2]])


def distance_to_outline(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distance (m) of each (x, y) point to the closed polyline through `corners`."""
    points = np.atleast_2d(points)
    best = np.full(len(points), np.inf)
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        ab = b - a
        s = np.clip((points - a) @ ab / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + s[:, None] * ab), axis=1))
    return best


def holdable_force(A: np.ndarray, tau: np.ndarray) -> tuple[float, float]:
    """(largest, smallest) over in-plane directions of the force held by |A F| <= tau.

    A (n, 2): joint torque per unit force along the two plane axes; tau (n,) >= 0. The
    largest is the farthest vertex of the polygon (inf if the polygon is unbounded, i.e. A
    has rank < 2); the smallest its inscribed radius min_i tau_i / |A_i|."""
    norms = np.linalg.norm(A, axis=1)
    smallest = float(np.min(np.where(norms > 0, tau / np.where(norms > 0, norms, 1.0),
                                     np.inf)))
    if np.linalg.matrix_rank(A, tol=1e-9 * max(norms.max(), 1e-300)) < 2:
        return float("inf"), smallest
    largest = 0.0
    n = len(tau)
    for i in range(n):
        for j in range(i + 1, n):
            M = A[[i, j]]
            if abs(np.linalg.det(M)) < 1e-12 * norms[i] * norms[j]:
                continue
            for si in (-1.0, 1.0):
                for sj in (-1.0, 1.0):
                    F = np.linalg.solve(M, [si * tau[i], sj * tau[j]])
                    if np.all(np.abs(A @ F) <= tau * (1 + 1e-9) + 1e-12):
                        largest = max(largest, float(np.linalg.norm(F)))
    return largest, smallest


def stop_forces(plant, pen_tip_frame, joint_velocity_indices, X_WF, samples: PenSamples,
                torque_limit: np.ndarray) -> tuple[float, float]:
    """(stop_force, stop_force_weakest) [N] over the drawing samples (module docstring);
    torque_limit (T, n) per sample and leg joint."""
    context = plant.CreateDefaultContext()
    plane = X_WF.rotation().matrix()[:, :2]  # face x, y in world
    largest, smallest = 0.0, float("inf")
    for q, tau in zip(samples.q, torque_limit, strict=True):
        plant.SetPositions(context, q)
        J = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, pen_tip_frame, np.zeros(3), plant.world_frame(),
            plant.world_frame())[:, joint_velocity_indices]
        hi, lo = holdable_force(J.T @ plane, np.asarray(tau, dtype=float))
        largest, smallest = max(largest, hi), min(smallest, lo)
    return largest, smallest


def plot_pen_path(path, tip_xy, corners, drawing, *, title: str):
    """The pen tip's trace on the board (face frame, mm) over the commanded rectangle."""
    fig, ax = plt.subplots(figsize=(7, 6))
    closed = np.vstack([corners, corners[:1]]) * 1e3
    ax.plot(closed[:, 1], closed[:, 0], "k--", linewidth=1.0, label="commanded rectangle")
    ax.plot(tip_xy[~drawing, 1] * 1e3, tip_xy[~drawing, 0] * 1e3, color="0.6",
            linewidth=0.8, label="pen tip (approach, lift)")
    ax.plot(tip_xy[drawing, 1] * 1e3, tip_xy[drawing, 0] * 1e3, color="tab:blue",
            linewidth=1.0, label="pen tip (drawing)")
    ax.set(xlabel="board y [mm]", ylabel="board x (up) [mm]", title=title, aspect="equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_plots(out, harness, samples: PenSamples, leg_joints, corners, path_error,
                contact_threshold: float) -> list:
    """The run's story: pen path, path error, joint tracking, feedback vs limit, gains,
    contact force at the pen."""
    drawing = samples.phase == 1
    files = [plot_pen_path(out / "pen_path.png", samples.tip[:, :2], corners, drawing,
                           title="Pen tip on the board")]
    error = np.where(drawing, path_error, np.nan)
    files.append(plot_series(out / "path_error.png", samples.t, error[:, None] * 1e3,
                             ["distance to rectangle (drawing)"], ylabel="path error [mm]",
                             title="Pen tip against the rectangle, in the board plane"))
    link, command = harness.series("position_measured"), harness.series("position_command")
    cols = [link.names.index(n) for n in leg_joints]
    ccols = [command.names.index(n) for n in leg_joints]
    n = min(len(link.t), len(command.t))
    files.append(plot_tracking_error(out / "tracking_error.png", link.t[:n],
                                     command.values[:n, ccols] - link.values[:n, cols],
                                     list(leg_joints)))
    fb, lim = harness.series("feedback_torque"), harness.series("torque_limit")
    n = min(len(fb.t), len(lim.t))
    files.append(plot_torque_against_limit(out / "feedback_torque.png", fb.t[:n],
                                           fb.values[:n, cols], lim.values[:n, cols],
                                           list(leg_joints)))
    k, d = harness.series("stiffness"), harness.series("damping")
    n = min(len(k.t), len(d.t))
    files.append(plot_gains(out / "gains.png", k.t[:n], k.values[:n, cols],
                            d.values[:n, cols], list(leg_joints),
                            title="Impedance gains of the drawing leg"))
    friction = np.linalg.norm(samples.force[:, :2], axis=1)
    files.append(plot_contact_force(
        out / "pen_contact_force.png", samples.t,
        np.column_stack([samples.force[:, 2], friction]),
        ["normal (board on pen)", "friction (in plane)"], limit=contact_threshold,
        title="Contact force at the pen (dashed: the 'in contact' threshold)"))
    return files


def true_samples(harness, script) -> PenSamples:
    """The pen tip and the board's force on it, in the face frame, by the plant's truth at
    each period the script observed (the recorded sample nearest its time)."""
    plant = harness.station.plant
    tip_frame = plant.GetFrameByName(PEN_TIP_FRAME)
    X_FW = script.X_WF.inverse()
    force = harness.series("truth_pen_contact_force")
    t = np.array(script.times)
    q, tips, forces = [], [], []
    for row, context in recorded_truth(harness, t):
        q.append(plant.GetPositions(context))
        tips.append(X_FW @ tip_frame.CalcPoseInWorld(context).translation())
        forces.append(X_FW.rotation() @ force.values[row, :3])
    return PenSamples(t, np.array(q), np.array(tips), np.array(forces),
                      np.array(script.phases))


def analyse(harness, script) -> Analysis:
    params, samples = script.params, true_samples(harness, script)
    message = script.message
    if not message and script.laps_done < params.laps:
        message = (f"time budget {harness.time:.1f} s ran out after {script.laps_done} "
                   "laps")
    path_error = distance_to_outline(samples.tip[:, :2], script.corners)
    plots = write_plots(harness.out, harness, samples, script.leg_joints, script.corners,
                        path_error, params.contact_threshold)
    return Analysis(metrics(harness, script, samples, path_error),
                    {path.stem: path for path in plots},
                    {"params": dataclasses.asdict(params)}, message)


def metrics(harness, script, samples: PenSamples, path_error: np.ndarray) -> dict:
    params, config = script.params, harness.station.config
    drawing = samples.phase == 1
    error = path_error[drawing]
    normal = samples.force[drawing, 2]
    fb, lim = harness.series("feedback_torque"), harness.series("torque_limit")
    cols = [fb.names.index(n) for n in script.leg_joints]
    n = min(len(fb.t), len(lim.t))
    ratio = np.abs(fb.values[:n, cols]) / np.maximum(lim.values[:n, cols], 1e-12)
    nan = float("nan")
    stop, weakest = nan, nan
    if drawing.any():
        rows = np.searchsorted(lim.t, samples.t[drawing]).clip(0, len(lim.t) - 1)
        plant, _ = harness.world.ground_truth()
        joints = [plant.GetJointByName(f"{j}/spring") for j in script.leg_joints]
        stop, weakest = stop_forces(
            plant, plant.GetFrameByName(PEN_TIP_FRAME), [j.velocity_start() for j in joints],
            script.X_WF, dataclasses.replace(samples, q=samples.q[drawing]),
            lim.values[rows][:, cols])

    def stat(fn, values):
        return float(fn(values)) if len(values) else nan

    return {
        "laps": Metric.at_least(script.laps_done, params.laps),
        # The first lap waits for a settled press; at the timeout it starts anyway (fails).
        "settle_wait_s": Metric(script.settle_wait, "s", f"< {params.settle_timeout}",
                                script.settle_wait < params.settle_timeout - 1e-9),
        "rms_path_error_m": Metric.at_most(stat(lambda e: np.sqrt(np.mean(e**2)), error),
                                           params.rms_path_error_target, "m"),
        "max_path_error_m": Metric.at_most(stat(np.max, error), params.max_path_error_target,
                                           "m"),
        "contact_fraction": Metric.at_least(stat(np.mean, normal > params.contact_threshold),
                                            params.contact_fraction_target),
        "mean_contact_force_n": Metric(stat(np.mean, normal), "N"),
        "max_contact_force_n": Metric(stat(np.max, normal), "N"),
        # The ratio is clipped at 1, so the target is strict: 1 means the feedback saturated.
        "max_feedback_torque_ratio": Metric(float(ratio.max()), "", "< 1",
                                            bool(ratio.max() < 1.0)),
        "max_feedback_torque_ratio_drawing": Metric(
            stat(np.max, ratio[np.searchsorted(fb.t[:n], samples.t[drawing]).clip(0, n - 1)])),
        "stop_force_n": Metric.at_most(stop, params.stop_force_target, "N"),
        "stop_force_weakest_n": Metric(weakest, "N"),
        "robodyn_rate_hz": Metric(1.0 / config.robodyn_period, "Hz"),
        "real_time_factor": Metric(harness.real_time_factor),
        "sim_time_s": Metric(harness.time, "s"),
    }
