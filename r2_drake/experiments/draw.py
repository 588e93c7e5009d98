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

The script decides from what R2 senses: the pen's landing from the leg's six-axis load cell
(`observe`: the force along the pen, its tare taken with the pen still in the air in front of
the board), and it plans from the stanchion's and the board's design poses (the config) and
RoboDyn's kinematics; the board's friction is a parameter (`DrawParams.friction_coefficient`,
the nominal figure of models/README.md), not read from the simulator. The plant's truth (the
pen tip, the board's force on the pen) measures the run: `draw_analysis`. Geometry and
assumptions: diagrams/draw.yaml, models/README.md ("Draw experiment").
"""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from r2_drake.errors import ConfigError
from r2_drake.experiments.draw_analysis import analyse, rectangle_corners
from r2_drake.experiments.draw_params import DrawParams
from r2_drake.experiments.experiment import Result, Script, run_experiment
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.model.pen import PenConfig
from r2_drake.model.world import whiteboard_face
from r2_drake.robodyn.kinematics.goals import CartesianGoal
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from r2_drake.station import StationConfig


class DrawScript(Script):
    """Submits the approach, the laps and the lift; `observe` reads the load cell."""

    def __init__(self, harness: ExperimentHarness, params: DrawParams):
        super().__init__(harness)
        station = harness.station
        robot = station.config.robot
        self._log = harness.log
        self.gripper = robot.pen_gripper
        self.leg = self.gripper.split("/gripper/")[0]
        self.leg_joints = [n for n in station.columns("position_measured")
                           if n.startswith(self.leg + "/")]
        self.X_WF = whiteboard_face(station.config.world)  # the board where it was mounted
        X_WB = robot.stanchion_transform()
        X_WG = X_WB @ self.robot.commanded_frame_pose(robot.base_frame, self.gripper)
        self._X_BW = X_WB.inverse()
        pen = PenConfig()
        self._X_GT = RigidTransform([0.0, 0.0, pen.protrusion])
        # m: the commanded tip sits the felt's compression at the press force behind the face
        # (the board, 50 times stiffer than the felt, is left out; the integrator takes it).
        self.press_depth = params.press_force / pen.point_stiffness
        self.press = 0.0  # N, the press force currently commanded
        self.friction = params.friction_coefficient if params.friction_feedforward else 0.0
        # Pen normal to the board (tip z = -face z), roll about the pen kept from the start.
        z = -self.X_WF.rotation().matrix()[:, 2]
        x = X_WG.rotation().matrix()[:, 0]
        x = (x - (x @ z) * z) / np.linalg.norm(x - (x @ z) * z)
        self._R_WT = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
        self._cell = _PenLoadCell(self.robot, robot.base_frame, self.leg, self.gripper)
        self.corners = rectangle_corners(params.center, params.size)
        self.params = params
        self._duration = params.side_duration or None
        self._free = self.leg_joints
        self._stage, self._plan, self.laps_done = "approach", None, 0
        self.settle_wait = float("nan")  # s, approach done to first lap (nan: not reached)
        self._pressed_since = self._approach_done = None
        self.times, self.phases, self.normals = [], [], []  # per period: t, phase, sensed N

    def _goal(self, xy, height):
        """The Cartesian goal putting the pen tip at board point (x, y, height)."""
        p_WT = self.X_WF @ np.array([xy[0], xy[1], height])
        X_WG = RigidTransform(self._R_WT, p_WT) @ self._X_GT.inverse()
        return CartesianGoal((IkNode(self.gripper, self._X_BW @ X_WG),), tuple(self._free),
                             None, self._duration)

    def run(self):
        params, c = self.params, self.corners
        if not (yield from self._follow([self._goal(c[0], params.approach_distance)],
                                        "approach")):
            return
        self._stage = "tare"  # still in the air: what the cell reads without contact
        yield params.tare_time
        self._cell.tare()
        self._stage = "press"
        if not (yield from self._follow([self._goal(c[0], -self.press_depth)], "press")):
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
        """Ramps the press up; True once the sensed press has held for settle_time (or
        settle_timeout passed)."""
        params, normal = self.params, self.normals[-1]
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
        """Reads the load cell: the pen's press as sensed (0 before the tare)."""
        phase = {"lap": 1, "unpress": 2, "lift": 2}.get(self._stage, 0)
        normal = self._cell.press(tare=self._stage == "tare")
        self.times.append(t)
        self.phases.append(phase)
        self.normals.append(normal)
        self._log.log_fields("/pen", t, ["sensed_normal"], force=[normal])


class _PenLoadCell:
    """The leg's six-axis load cell as a pen-force sensor: the force along the pen [N], the
    cell's reading less its tare (the mean over the readings taken in the air, which holds
    the foot's and pen's weight). The cell and the gripper are one rigid part, so the pen's
    axis (the gripper's z) is fixed in the cell frame: from RoboDyn's model."""

    def __init__(self, robot, base: str, leg: str, gripper: str):
        self._robot = robot
        cell = f"{leg}/ati"
        columns = robot.station.columns("load_cell_wrench")
        self._force = [columns.index(f"{cell}/{axis}") for axis in ("fx", "fy", "fz")]
        ik, q = robot.inverse_kinematics(base), robot.read("position_command")
        R_CG = (ik.frame_pose(q, cell).inverse() @ ik.frame_pose(q, gripper)).rotation()
        self._axis = R_CG.matrix()[:, 2]
        self._in_air, self._tare = [], None

    def press(self, tare: bool) -> float:
        force = self._robot.read("load_cell_wrench")[self._force]
        if tare:
            self._in_air.append(force)
        return 0.0 if self._tare is None else float((force - self._tare) @ self._axis)

    def tare(self) -> None:
        self._tare = np.mean(self._in_air, axis=0)


def _side_time(d: float, v: float, a: float) -> float:
    """Rest-to-rest trapezoid duration over d (m) at limits v (m/s), a (m/s^2)."""
    return d / v + v / a if d > v * v / a else 2.0 * np.sqrt(d / a)


def time_budget(config: StationConfig, params: DrawParams) -> float:
    """An upper bound on the run's simulated time (s): the supervisor ends it earlier."""
    manager = config.trajectory_manager
    v, a = manager.v_max_linear, manager.a_max_linear
    side = [_side_time(params.size[i % 2], v, a) for i in range(4)]
    if params.side_duration:
        side = [max(s, params.side_duration) for s in side]
    reach = (2 * _side_time(0.3, v, a) + _side_time(params.approach_distance, v, a)
             + params.tare_time + params.settle_timeout + params.press_ramp_time)
    return 1.5 * (params.laps * (sum(side) + 0.2) + reach) + 2.0


def check_setup(config: StationConfig) -> None:
    if config.robot.floating:
        raise ConfigError("robot.floating = true; the draw experiment plans from the "
                          "stanchion's pose (robot.stanchion_pose): set it false")
    if not config.robot.pen_gripper:
        raise ConfigError("robot.pen_gripper is empty; the draw experiment needs a pen")
    if not config.world.whiteboard:
        raise ConfigError("world.whiteboard is empty; the draw experiment needs a board")
    if config.inverse_dynamics.contact_frame != config.robot.pen_gripper:
        raise ConfigError(f"inverse_dynamics.contact_frame = "
                          f"{config.inverse_dynamics.contact_frame!r}; the draw experiment "
                          f"presses the pen through it: set it to robot.pen_gripper = "
                          f"{config.robot.pen_gripper!r}")


def run(*, config: StationConfig, out, params: DrawParams | None = None,
        record_html: bool = True, name: str = "draw") -> Result:
    """Draw `params.laps` rectangles; writes DIR/draw.{html,mcap}, plots and summary.json."""
    params = params or DrawParams()
    params.check()
    check_setup(config)
    period = config.robodyn_period
    return run_experiment(
        name, config, out, script=lambda harness: DrawScript(harness, params), analyse=analyse,
        end_time=time_budget(config, params), record_html=record_html,
        extra_series=[("truth_plant_state", period), ("truth_pen_contact_force", period)],
        title=lambda script: f"{name}: {script.laps_done}/{params.laps} laps")
