"""Line drawing (paper IV-B): a leg holding a pen draws a rectangle on the whiteboard, lap
after lap, stiff (wn 20 rad/s, zeta 1.2) yet with feedback torque limits low enough that a
person could stop it.

The script (`DrawScript`, the paper's supervisor, Fig. 3) talks to RoboDyn only through the
station's `Supervisor`: a two-step plan brings the pen in front of the first corner and onto the
board face, commanded `press_force / pen stiffness` behind it (the felt's compression at that
force). The press itself is a force: once the approach is done the supervisor ramps the
contact wrench Inverse Dynamics feeds forward at the gripper (`press_force` along the pen,
into the board) up over `press_ramp_time`, so the joints hold it without a tracking error;
while a side is drawn the wrench also pushes the board's friction, mu * press_force, along it
(`friction_feedforward`), so the tip does not trail the command into the next corner.
(A press commanded as a position the board blocks, 8 mm behind the face, left a joint error
that the leg's joint impedance turned into a 5-6 mm in-plane push of the tip as well: the
off-diagonal terms of the Cartesian compliance J K^-1 J^T; models/README.md.) Once the pen
has pressed for `settle_time` without a break (the landing settled, as a person lets the pen
land before drawing), one four-step Plan per lap sends Cartesian goals corner to corner (each
a straight line under the Cartesian trapezoid limits, orientation held with the pen normal
to the board); after the last lap the press is ramped down and the pen lifted. Poses go in
RoboDyn's base frame; RoboDyn's rigid model has no pen, so each goal is for the gripper tip
frame, offset back along the pen, and the press wrench is applied there.

Every RoboDyn period the script also samples the plant (`observe`): positions (for Jacobians after
the run), the pen tip in the board face frame, and the board's contact force on the pen;
these go to the MCAP log as `/pen` as well. Metrics and the stop-force definition:
`draw_analysis`. Geometry and assumptions: diagrams/draw.yaml, models/README.md ("Draw
experiment").
"""

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from r2_drake.experiments.draw_analysis import (
    PenSamples,
    distance_to_outline,
    rectangle_corners,
    stop_forces,
    write_plots,
)
from r2_drake.experiments.draw_params import DrawParams
from r2_drake.experiments.experiment import Analysis, Result, Script, run_experiment
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.io.summary import Metric
from r2_drake.model.pen import PEN_BODY, PEN_MODEL, PEN_TIP_FRAME, PenConfig
from r2_drake.robodyn.kinematics.goals import CartesianGoal
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from r2_drake.station import StationConfig


class DrawScript(Script):
    """Submits the approach, the laps and the lift; `observe` samples the pen every period."""

    def __init__(self, harness: ExperimentHarness, params: DrawParams):
        super().__init__(harness)
        station = harness.station
        self._harness = harness
        plant, self._plant_context = self.world.ground_truth()
        self._plant = plant
        robot = station.config.robot
        self.gripper = robot.pen_gripper
        self.leg = self.gripper.split("/gripper/")[0]
        self.leg_joints = [n for n in station.columns("position_measured")
                           if n.startswith(self.leg + "/")]
        board = plant.GetModelInstanceByName(station.world.whiteboard)
        ctx = self._plant_context
        self.X_WF = plant.GetFrameByName("face", board).CalcPoseInWorld(ctx)
        self.tip_frame = plant.GetFrameByName(PEN_TIP_FRAME)
        self._pen_body = plant.GetBodyByName(PEN_BODY, plant.GetModelInstanceByName(PEN_MODEL))
        X_WB = self.world.frame_pose(robot.base_frame)
        X_WG = self.world.frame_pose(self.gripper)
        self._X_BW = X_WB.inverse()
        pen = PenConfig()
        self._X_GT = RigidTransform([0.0, 0.0, pen.protrusion])
        # m: the commanded tip sits the felt's compression at the press force behind the face
        # (the board, 50 times stiffer than the felt, is left out; the integrator takes it).
        self.press_depth = params.press_force / pen.point_stiffness
        self.press = 0.0  # N, the press force currently commanded
        self.friction = _friction(station, self._pen_body, board) \
            if params.friction_feedforward else 0.0
        # Pen normal to the board (tip z = -face z), roll about the pen kept from the start.
        z = -self.X_WF.rotation().matrix()[:, 2]
        x = X_WG.rotation().matrix()[:, 0]
        x = (x - (x @ z) * z) / np.linalg.norm(x - (x @ z) * z)
        self._R_WT = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
        self.corners = rectangle_corners(params.center, params.size)
        self.params = params
        self._duration = params.side_duration or None
        self._free = self.leg_joints
        self._stage, self._plan, self.laps_done, self._normal = "approach", None, 0, 0.0
        self.settle_wait = float("nan")  # s, approach done to first lap (nan: not reached)
        self._pressed_since = self._approach_done = None
        self._rows = {k: [] for k in ("t", "q", "tip", "force", "phase")}

    def _goal(self, xy, height):
        """The Cartesian goal putting the pen tip at board point (x, y, height)."""
        p_WT = self.X_WF @ np.array([xy[0], xy[1], height])
        X_WG = RigidTransform(self._R_WT, p_WT) @ self._X_GT.inverse()
        return CartesianGoal((IkNode(self.gripper, self._X_BW @ X_WG),), tuple(self._free),
                             None, self._duration)

    def run(self):
        params, c = self.params, self.corners
        if not (yield from self._follow([self._goal(c[0], params.approach_distance),
                                         self._goal(c[0], -self.press_depth)], "approach")):
            return
        self._stage, self._approach_done = "settle", self.robot.time
        while not self._settled(self.robot.time):
            yield self.period
        for lap in range(1, self.params.laps + 1):
            self._stage = "lap"
            if not (yield from self._follow(
                    [self._goal(c[i % 4], -self.press_depth) for i in (1, 2, 3, 4)],
                    f"lap {lap}", each_period=self._press_along_side)):
                return
            self.laps_done = lap
        self._stage, start = "unpress", self.robot.time
        while (ramp := self._ramp(start, self.robot.time)) < 1.0:
            self._set_press(params.press_force * (1.0 - ramp))
            yield self.period
        self._set_press(0.0)
        self._stage = "lift"
        yield from self._follow([self._goal(c[0], params.approach_distance)], "lift")

    progress_unit = "lap"

    def progress(self) -> tuple[int, int]:
        return self.laps_done, self.params.laps

    def _follow(self, steps, name, each_period=None):
        """Submits a plan and waits for it (calling `each_period(status)` while it runs); True
        when it is done, False (with the message) when it failed or was interrupted. The
        monitor's status is read once a period."""
        self._plan = self.robot.submit_plan(steps, name)
        while True:
            yield self.period
            status = self.robot.status()
            state = status.plan(self._plan).state
            if state in ("failed", "interrupted"):
                self.message = f"{name} plan {state}: " + "; ".join(status.events[-3:])
                return False
            if state == "done":
                return True
            if each_period is not None:
                each_period(status)

    def _press_along_side(self, status) -> None:
        self._set_press(self.params.press_force, self._side_direction(status))

    def _side_direction(self, status):
        """Unit vector (face x, y) of the side the active goal of the lap draws."""
        if status.active is None or status.goal(status.active).plan_id != self._plan:
            return None
        i = status.goal(status.active).step
        d = self.corners[(i + 1) % 4] - self.corners[i]
        return d / np.linalg.norm(d)

    def _set_press(self, force: float, along=None) -> None:
        """The press as the contact wrench at the gripper: `force` N along the pen (into the
        board) at the pen tip, plus friction * force along `along` (a unit vector in the board
        plane, face x, y: the side being drawn), expressed in the gripper frame."""
        f_T = np.array([0.0, 0.0, force])
        if along is not None:
            f_F = self.friction * force * np.array([along[0], along[1], 0.0])
            f_T = f_T + self._R_WT.inverse() @ (self.X_WF.rotation() @ f_F)
        f_G = f_T  # the tip frame is the gripper frame moved along its z
        p_GT = self._X_GT.translation()
        self.robot.set_contact_wrench(np.concatenate([np.cross(p_GT, f_G), f_G]))
        self.press = force

    def _ramp(self, since: float, t: float) -> float:
        """0 to 1 over press_ramp_time from `since`."""
        ramp = self.params.press_ramp_time
        return 1.0 if ramp <= 0 else float(np.clip((t - since) / ramp, 0.0, 1.0))

    def _settled(self, t) -> bool:
        """Ramps the press up; True once it has held for settle_time (or settle_timeout
        passed)."""
        params, normal = self.params, self._normal
        ramp = self._ramp(self._approach_done, t)
        self._set_press(params.press_force * ramp)
        if normal <= params.contact_threshold:
            self._pressed_since = None
        elif self._pressed_since is None:
            self._pressed_since = t
        pressed = self._pressed_since is not None and t - self._pressed_since >= \
            params.settle_time - 1e-9
        if (pressed and ramp >= 1.0) or t - self._approach_done >= params.settle_timeout - 1e-9:
            self.settle_wait = t - self._approach_done
            return True
        return False

    def observe(self, t: float) -> None:
        """Samples the pen: tip in the board face frame, the board's force on it."""
        phase = {"approach": 0, "settle": 0, "lap": 1}.get(self._stage, 2)
        plant, ctx = self._plant, self._plant_context
        X_FW = self.X_WF.inverse()
        tip = X_FW @ self.tip_frame.CalcPoseInWorld(ctx).translation()
        force_W = np.zeros(3)
        results = plant.get_contact_results_output_port().Eval(ctx)
        pen = self._pen_body.index()
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            if info.bodyB_index() == pen:
                force_W += info.contact_force()
            elif info.bodyA_index() == pen:
                force_W -= info.contact_force()
        force = X_FW.rotation() @ force_W
        for key, value in (("t", t), ("q", plant.GetPositions(ctx)), ("tip", tip),
                           ("force", force), ("phase", phase)):
            self._rows[key].append(value)
        self._harness.log.log_fields("/pen", t, ["x", "y", "z"], tip=tip, force=force)
        self._normal = float(force[2])

    def samples(self) -> PenSamples:
        return PenSamples(*(np.array(self._rows[k]) for k in ("t", "q", "tip", "force",
                                                              "phase")))


def _side_time(d: float, v: float, a: float) -> float:
    """Rest-to-rest trapezoid duration over d (m) at limits v (m/s), a (m/s^2)."""
    return d / v + v / a if d > v * v / a else 2.0 * np.sqrt(d / a)


def _friction(station, pen_body, board) -> float:
    """The pen-board friction coefficient as Drake combines the two contact materials
    (dynamic coefficients, 2 a b / (a + b))."""
    plant, inspector = station.plant, station.scene_graph.model_inspector()

    def mu(body):
        (geometry, *_) = plant.GetCollisionGeometriesForBody(body)
        props = inspector.GetProximityProperties(geometry)
        return props.GetProperty("material", "coulomb_friction").dynamic_friction()

    (board_body,) = [plant.get_body(i) for i in plant.GetBodyIndices(board)
                     if plant.GetCollisionGeometriesForBody(plant.get_body(i))]
    a, b = mu(pen_body), mu(board_body)
    return 2 * a * b / (a + b) if a + b > 0 else 0.0


def time_budget(config: StationConfig, params: DrawParams) -> float:
    """An upper bound on the run's simulated time (s): the supervisor ends it earlier."""
    manager = config.trajectory_manager
    v, a = manager.v_max_linear, manager.a_max_linear
    side = [_side_time(params.size[i % 2], v, a) for i in range(4)]
    if params.side_duration:
        side = [max(s, params.side_duration) for s in side]
    reach = (2 * _side_time(0.3, v, a) + _side_time(params.approach_distance, v, a)
             + params.settle_timeout + params.press_ramp_time)
    return 1.5 * (params.laps * (sum(side) + 0.2) + reach) + 2.0


def check_setup(config: StationConfig) -> None:
    if not config.robot.pen_gripper:
        raise ValueError("robot.pen_gripper is empty; the draw experiment needs a pen")
    if not config.world.whiteboard:
        raise ValueError("world.whiteboard is empty; the draw experiment needs a board")
    if config.inverse_dynamics.contact_frame != config.robot.pen_gripper:
        raise ValueError(f"inverse_dynamics.contact_frame = "
                         f"{config.inverse_dynamics.contact_frame!r}; the draw experiment "
                         f"presses the pen through it: set it to robot.pen_gripper = "
                         f"{config.robot.pen_gripper!r}")


def run(*, config: StationConfig, out, params: DrawParams | None = None,
        record_html: bool = True, name: str = "draw") -> Result:
    """Draw `params.laps` rectangles; writes DIR/draw.{html,mcap}, plots and summary.json."""
    params = params or DrawParams()
    params.check()
    check_setup(config)
    return run_experiment(
        name, config, out, script=lambda h: DrawScript(h, params), analyse=_analyse,
        end_time=time_budget(config, params), record_html=record_html,
        title=lambda script: f"{name}: {script.laps_done}/{params.laps} laps")


def _analyse(harness, script: DrawScript) -> Analysis:
    params, samples = script.params, script.samples()
    message = script.message
    if not message and script.laps_done < params.laps:
        message = (f"time budget {harness.time:.1f} s ran out after {script.laps_done} "
                   "laps")
    plots = write_plots(harness.out, harness, samples, script.leg_joints, script.corners,
                        _path_error(samples, script), params.contact_threshold)
    return Analysis(_metrics(harness, script, samples, params, harness.station.config),
                    {path.stem: path for path in plots},
                    {"params": dataclasses.asdict(params)}, message)


def _path_error(samples: PenSamples, supervisor: DrawScript) -> np.ndarray:
    return distance_to_outline(samples.tip[:, :2], supervisor.corners)


def _metrics(harness, supervisor: DrawScript, samples: PenSamples, params: DrawParams,
             config: StationConfig) -> dict:
    drawing = samples.phase == 1
    error = _path_error(samples, supervisor)[drawing]
    normal = samples.force[drawing, 2]
    fb, lim = harness.series("feedback_torque"), harness.series("torque_limit")
    cols = [fb.names.index(n) for n in supervisor.leg_joints]
    n = min(len(fb.t), len(lim.t))
    ratio = np.abs(fb.values[:n, cols]) / np.maximum(lim.values[:n, cols], 1e-12)
    nan = float("nan")
    stop, weakest = nan, nan
    if drawing.any():
        rows = np.searchsorted(lim.t, samples.t[drawing]).clip(0, len(lim.t) - 1)
        plant, _ = harness.world.ground_truth()
        joints = [plant.GetJointByName(f"{j}/spring") for j in supervisor.leg_joints]
        stop, weakest = stop_forces(
            plant, supervisor.tip_frame, [j.velocity_start() for j in joints],
            supervisor.X_WF, dataclasses.replace(samples, q=samples.q[drawing]),
            lim.values[rows][:, cols])

    def stat(fn, values):
        return float(fn(values)) if len(values) else nan

    return {
        "laps": Metric.at_least(supervisor.laps_done, params.laps),
        # The first lap waits for a settled press; at the timeout it starts anyway (fails).
        "settle_wait_s": Metric(supervisor.settle_wait, "s", f"< {params.settle_timeout}",
                                supervisor.settle_wait < params.settle_timeout - 1e-9),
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
