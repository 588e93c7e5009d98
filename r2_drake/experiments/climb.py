"""ARGOS simulated-microgravity climbing (paper IV-A), hand over hand along a handrail run.

The floating robot, offloaded at its ARGOS support, starts with its left gripper on
`handrail_0` and the right leg free. Each step, the reaching leg R and the base leg B:

1. release (not on the first step: R starts free): the weld unlocks and the opening jaws'
   pull on the rail fades out over the closing time, so the closed chain opens gently;
2. lift R's gripper; on R's first step, calibrate its end-effector sensor's bias on the base
   handrail (`Climb.calibrate`); then reach to the approach pose above the operator's
   approximate place of the next handrail: a joint goal to the multi-node IK solution (when
   the pelvis must advance over the new base, the pelvis is a second node and both legs'
   joints are free);
3. visual servo: every `servo_period` the end-effector sensor sees the handrail relative to
   the gripper (true pose plus bias and noise, `sensor_frames` frames averaged, the
   calibrated bias removed) and a Cartesian correction is sent, until the correction is
   below `servo_tolerance`;
4. lower onto the sensed grasp point (no servoing there: it was tried while the legs were
   damping-capped and soft, and did not converge below 1.5-2 mm; the stiff legs now reach
   the point within 1 mm); once the tip has settled, if it is within
   `capture_radius` of the true grasp point, close the gripper and soften R (wn 0.5, zeta
   1.5): the closing jaws draw the tip onto the rail (`r2_drake.model.grasp`), the grip
   locks once it is seated;
5. base switch: every leg joint is re-commanded to where it is (the grasp pulled R), R becomes
   RoboDyn's base and strong and stiff, B weak and gravity-compensated, all blended.

Both legs stiff (wn 20, zeta 1.2), base strong (100 N m) and reaching leg weak (20 N m), the
impedance integrators on (diagrams/multiloop_gains.yaml): the paper's settings.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform

from r2_drake.experiments.climb_params import ClimbParams
from r2_drake.experiments.climb_report import analyse
from r2_drake.experiments.experiment import Result, Script, run_experiment
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.model.builder import X_WORLD_ROBOT_BASE
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from r2_drake.station import StationConfig, load_station_config

LEGS = ("r2/left_leg", "r2/right_leg")


@dataclasses.dataclass
class StepRecord:
    leg: str
    rail: str
    t_start: float
    tip_start: np.ndarray
    t_grasp: float = float("nan")
    grasp_error: float = float("nan")
    reach: float = float("nan")
    grasped: bool = False
    finished: bool = False  # grasped and the base switched to it
    corrections: int = 0


class ClimbScript(Script):
    """The supervisor's climb (`run`, step after step) and its records."""

    def __init__(self, harness: ExperimentHarness, params: ClimbParams):
        super().__init__(harness)
        config = harness.station.config
        self.params, self.h = params, harness
        # The end-effector sensor's noise: its own seed plus the station's sensor-noise seed,
        # so a sweep over plant.sensors.seed draws new camera frames too (the default run,
        # both 0, is unchanged).
        self.rng = np.random.default_rng(params.seed + config.plant.sensors.seed)
        self.base = config.robot.base_frame
        self.steps: list[StepRecord] = []
        self.base_switches = 0
        self.bias: dict[str, np.ndarray] = {}  # each leg's calibrated sensor bias [m]
        self._start(config)

    # --- geometry -----------------------------------------------------------------------
    @staticmethod
    def tip(leg: str) -> str:
        return f"{leg}/gripper/tip"

    def joints(self, leg: str) -> list[str]:
        return self.robot.joint_names(f"{leg}/joint")

    def grasp_pose(self, rail: str) -> RigidTransform:
        return self.world.grasp_target_pose(rail)

    def actual_pose(self, frame: str) -> RigidTransform:
        return self.world.frame_pose(frame)

    def base_pose(self) -> RigidTransform:
        """X_WB: RoboDyn's base frame in the world (the base gripper, welded to its rail)."""
        return self.actual_pose(self.base)

    def commanded_pose(self, frame: str) -> RigidTransform:
        """X_BF of `frame` at the current commands, on RoboDyn's model rooted at the base."""
        return self.robot.commanded_frame_pose(self.base, frame)

    # --- set-up -------------------------------------------------------------------------
    def _start(self, config: StationConfig) -> None:
        p = self.params
        X_WB = self.grasp_pose(config.robot.initial_grasp)
        ik = self.robot.inverse_kinematics(self.base)
        names = self.robot.joint_names()
        seed = np.array([0.5 if n.endswith(("joint3", "joint5")) else 0.0 for n in names])
        X_Wr = RigidTransform(p.pelvis_start) @ X_WORLD_ROBOT_BASE
        free = self.joints(LEGS[0]) + self.joints(LEGS[1])
        # Seeded from the posture over the first handrail, so that the first reach stays in
        # the same branch of the leg's inverse kinematics (the Jacobian IK is local).
        first = RigidTransform([0.0, 0.0, p.approach_height]) @ self.grasp_pose("handrail_1")
        hover = RigidTransform(p.hover_start) @ X_WB
        for X_WT in (first, hover):
            result = ik.solve(seed, [IkNode("r2/robot_base", X_WB.inverse() @ X_Wr),
                                     IkNode(self.tip(LEGS[1]), X_WB.inverse() @ X_WT)],
                              free_joints=free)
            seed = result.q
        if not result.converged:
            raise ValueError(f"pelvis_start {p.pelvis_start} / hover_start {p.hover_start}: "
                             f"no posture reaches them (residual {result.position_residual:.3g}"
                             " m); choose closer values")
        posture = {n: float(q) for n, q in zip(names, result.q, strict=True)
                   if "/joint" in n and "gripper" not in n}
        self.h.station.initialize(self.h.context, posture)
        base_leg, free_leg = LEGS
        self._set_roles(base=base_leg, reaching=free_leg)

    def _set_roles(self, *, base: str, reaching: str) -> None:
        p, robot = self.params, self.robot
        robot.set_torque_limits({base: p.strong, reaching: p.weak})
        robot.set_gravity_scale({base: p.base_gravity_scale, reaching: 1.0})
        for leg in LEGS:
            robot.set_desired_dynamics([leg], natural_frequency=p.stiff[0],
                                       damping_ratio=p.stiff[1])

    # --- goals --------------------------------------------------------------------------
    def wait_for(self, goal_id: int):
        return lambda t: self.robot.goal_finished(goal_id)

    def succeeded(self, goal_id: int) -> bool:
        record = self.robot.goal(goal_id)
        if record.state != "done":
            self.message = f"goal {goal_id} ({record.kind}) {record.state}: {record.message}"
        return record.state == "done"

    def cartesian(self, targets: dict[str, RigidTransform], free: list[str], duration):
        """Goal id of a Cartesian goal; `targets` are world poses, sent in the base frame."""
        X_BW = self.base_pose().inverse()
        nodes = [(frame, X_BW @ X_W) for frame, X_W in targets.items()]
        return self.robot.submit_cartesian_goal(nodes, free, base=self.base, duration=duration)

    def joint_move(self, targets: dict[str, RigidTransform], free: list[str], duration):
        """Goal id of a joint goal to the IK solution of `targets` (world poses): the long
        reach goes in joint space (synchronised trapezoids), where a straight Cartesian path
        could cross a singular posture; None (and `failure`) if IK finds no solution."""
        X_BW = self.base_pose().inverse()
        q = self.robot.read("position_command")
        result = self.robot.inverse_kinematics(self.base).solve(
            q, [IkNode(frame, X_BW @ X_W) for frame, X_W in targets.items()], free)
        if not result.converged:
            self.message = (f"no posture reaches {sorted(targets)} (residual "
                            f"{result.position_residual:.3g} m)")
            return None
        names = self.robot.joint_names()
        goal = {n: float(result.q[names.index(n)]) for n in free}
        return self.robot.submit_joint_goal(goal, duration=duration)

    def jaws(self, leg: str, angle: float, duration: float | None = None):
        return self.robot.submit_joint_goal({f"{leg}/gripper/jawLeft": angle},
                                            duration=duration or self.params.jaw_duration)

    def _sensor(self, leg: str, rail: str, frames: int) -> tuple[RigidTransform, np.ndarray]:
        """The end-effector sensor's view of `rail`: the true X_TG, and its translation as
        the mean of `frames` frames (the tip is still over them), each off by the bias and
        its own noise."""
        p = self.params
        X_TG = self.actual_pose(self.tip(leg)).inverse() @ self.grasp_pose(rail)
        noise = p.sensor_noise * self.rng.standard_normal((frames, 3))
        return X_TG, X_TG.translation() + np.asarray(p.sensor_bias) + noise.mean(axis=0)

    def calibrate(self, leg: str) -> None:
        """Estimate `leg`'s sensor bias on the base handrail, whose grasp frame is the base
        frame (the base gripper holds it): the sensor's reading of it against its place
        from the tip by the kinematics of the MEASURED joint angles (RoboDyn's model). A
        hand-eye calibration on a target at a known place, as a real robot's."""
        p = self.params
        rail = self.world.held()[self.base]
        X_BT = self.robot.inverse_kinematics(self.base).frame_pose(
            self.measured_q(), self.tip(leg))
        reading = self._sensor(leg, rail, p.calibration_frames)[1]
        self.bias[leg] = reading - X_BT.inverse().translation()

    def measured_q(self) -> np.ndarray:
        """RoboDyn's joint vector: the commands, with the measured link angles where the
        drives sense them (the series-elastic joints: every leg joint)."""
        names = self.robot.joint_names()
        q = self.robot.read("position_command")
        for name, value in self.robot.read_named("position_measured").items():
            if name in names:
                q[names.index(name)] = value
        return q

    def sensed_grasp(self, leg: str, rail: str) -> RigidTransform:
        """The grasp frame as the end-effector sensor sees it (bias calibrated out), in the
        world through the COMMANDED tip: X_W_T,cmd X_T_G,sensed (the camera measures X_T_G)."""
        X_TG, translation = self._sensor(leg, rail, self.params.sensor_frames)
        X_TG_sensed = RigidTransform(X_TG.rotation(), translation - self.bias[leg])
        return self.base_pose() @ self.commanded_pose(self.tip(leg)) @ X_TG_sensed

    # --- the script ---------------------------------------------------------------------
    def run(self):
        p = self.params
        yield p.startup_wait  # the springs take up the load before anything moves
        for k in range(1, p.steps + 1):
            reaching, base = LEGS[k % 2], LEGS[(k + 1) % 2]
            rail = f"handrail_{k}"
            ok = yield from self.step(reaching, base, rail, release=k > 1)
            if not ok:
                return

    def step(self, reaching: str, base: str, rail: str, *, release: bool):
        p, tip = self.params, self.tip(reaching)
        record = StepRecord(reaching, rail, self.robot.time, self.actual_pose(tip).translation())
        self.steps.append(record)
        goal = self.jaws(reaching, p.jaw_open)
        if release:  # the opening jaws let go over the closing time, as they took hold
            rail_held = self.world.held()[tip]
            self.world.grasp(tip, None)
            yield from self.pull(tip, rail_held, reverse=True)
        yield self.wait_for(goal)
        up = RigidTransform([0.0, 0.0, p.lift_height])
        goal = self.cartesian({tip: up @ self.base_pose() @ self.commanded_pose(tip)},
                              self.joints(reaching), p.lift_duration)
        yield self.wait_for(goal)
        if not self.succeeded(goal):
            return False
        if reaching not in self.bias:
            yield p.calibration_wait  # still, then the frames are read
            self.calibrate(reaching)
        # Reach over the operator's approximate place (and bring the pelvis over the base).
        X_WG = self.grasp_pose(rail)
        approach = RigidTransform([0.0, 0.0, p.approach_height])
        targets = {tip: approach @ RigidTransform(p.operator_error) @ X_WG}
        free = self.joints(reaching)
        pelvis = self.base_pose().translation()[0] + p.pelvis_ahead
        X_Wr = self.actual_pose("r2/robot_world")
        if abs(X_Wr.translation()[0] - pelvis) > 0.01:
            target = [pelvis, *p.pelvis_start[1:]]
            targets["r2/robot_base"] = RigidTransform(target) @ X_WORLD_ROBOT_BASE
            free = free + self.joints(base)
        goal = self.joint_move(targets, free, p.reach_duration)
        if goal is None:
            return False
        yield self.wait_for(goal)
        if not self.succeeded(goal):
            return False
        # Visual servo at low rate over the approach pose, then lower onto the rail.
        X_WG_sensed = yield from self.servo(record, reaching, rail, approach, p.servo_tolerance)
        if X_WG_sensed is None:
            return False
        goal = self.cartesian({tip: X_WG_sensed}, self.joints(reaching), p.lower_duration)
        yield self.wait_for(goal)
        if not self.succeeded(goal):
            return False
        yield from self.settle(tip)
        return (yield from self.grasp(record, reaching, base, rail))

    def servo(self, record: StepRecord, leg: str, rail: str, offset: RigidTransform,
              tolerance: float):
        """Every `servo_period` the sensor sees the rail and `leg`'s tip is sent to `offset`
        from the sensed grasp frame, until the correction is below `tolerance`. Returns the
        last sensed grasp frame (world), None (and `failure`) if a correction failed."""
        p, tip = self.params, self.tip(leg)
        for _ in range(p.servo_max_corrections):
            yield p.servo_period
            yield from self.settle(tip)
            X_WG_sensed = self.sensed_grasp(leg, rail)
            wanted = offset @ X_WG_sensed
            now = self.base_pose() @ self.commanded_pose(tip)
            if np.linalg.norm(wanted.translation() - now.translation()) < tolerance:
                break
            record.corrections += 1
            goal = self.cartesian({tip: wanted}, self.joints(leg), None)
            yield self.wait_for(goal)
            if not self.succeeded(goal):
                return None
        return X_WG_sensed

    def settle(self, tip: str):
        """Wait (up to `settle_timeout`) until the tip, by the kinematics of the measured
        joint angles, moves less than `settle_tolerance` in `settle_period`. The reaching
        leg's distal joints render little stiffness (M_jj wn^2) and its integrators are slow
        (ki 20 N m/(rad s)), so the tip still creeps, mm from its command, for seconds after
        RoboDyn's goal ended; the servo's correction (X_W_T,cmd X_TG: the command moved by
        the tip's remaining error) holds only once that error stops changing (measured: a
        reading 0.5 s after a correction over-corrected, in 2-5 mm swings)."""
        p = self.params
        deadline = self.robot.time + p.settle_timeout
        while self.robot.time < deadline:
            before = self.measured_tip(tip)
            yield p.settle_period
            if np.linalg.norm(self.measured_tip(tip) - before) < p.settle_tolerance:
                return

    def measured_tip(self, tip: str) -> np.ndarray:
        """The tip's position in the base frame by RoboDyn's kinematics of the measured
        joint angles (m)."""
        return self.robot.inverse_kinematics(self.base).frame_pose(
            self.measured_q(), tip).translation()

    def grasp(self, record: StepRecord, reaching: str, base: str, rail: str):
        p, tip = self.params, self.tip(reaching)
        record.t_grasp = self.robot.time
        position = self.actual_pose(tip).translation()
        record.grasp_error = float(np.linalg.norm(position - self.grasp_pose(rail).translation()))
        record.reach = float(np.linalg.norm(position - record.tip_start))
        if record.grasp_error > p.capture_radius:
            self.message = (f"{reaching} missed {rail}: {record.grasp_error:.4f} m from the "
                            f"grasp point (capture radius {p.capture_radius} m)")
            return False
        # Close and soften: the jaws draw the tip onto the rail, the soft leg yields.
        self.robot.set_desired_dynamics([reaching], natural_frequency=p.soft[0],
                                        damping_ratio=p.soft[1])
        goal = self.jaws(reaching, p.jaw_contact)  # the plates come up to the bar
        yield from self.pull(tip, rail)
        deadline = self.robot.time + p.seat_timeout
        yield lambda t: t >= deadline or self._seated(tip, rail)
        if not self._seated(tip, rail):
            self.message = f"{reaching} did not seat on {rail} within {p.seat_timeout} s"
            return False
        self.world.grasp(tip, rail)
        record.grasped = True
        yield self.wait_for(goal)
        goal = self.jaws(reaching, p.jaw_closed, duration=p.squeeze_duration)  # and grip it
        yield self.wait_for(goal)
        yield p.grasp_wait
        # Base switch: commands to where the joints are, then the new base takes over.
        settle = {n: q for n, q in self.robot.read_named("position_measured").items()
                  if n.startswith(LEGS)}
        goal = self.robot.submit_joint_goal(settle, duration=p.settle_duration)
        yield self.wait_for(goal)
        self.base = tip
        self.robot.set_base(tip)
        self.base_switches += 1
        self._set_roles(base=reaching, reaching=base)
        yield p.blend_wait
        record.finished = True
        return True

    def pull(self, tip: str, rail: str, *, reverse: bool = False):
        """Ramp the jaws' pull on `rail` up (closing) or down (opening) over closing_time."""
        steps = max(1, round(self.params.closing_time / self.period))
        for i in range(steps + 1):
            closure = 1.0 - i / steps if reverse else i / steps
            self.world.set_capture(tip, rail, closure)
            yield self.period

    def _seated(self, tip: str, rail: str) -> bool:
        error = self.actual_pose(tip).translation() - self.grasp_pose(rail).translation()
        return bool(np.linalg.norm(error) < self.params.seat_tolerance)

    def progress(self) -> tuple[int, int]:
        return sum(s.finished for s in self.steps), self.params.steps


def run(*, params: ClimbParams | None = None, out: Path, end_time: float = 150.0,
        config: StationConfig | None = None, record_html: bool = True) -> Result:
    """Run the climb; writes DIR/climb.{html,mcap}, plots and summary.json."""
    params = params or ClimbParams()
    config = config or load_station_config(params.station)
    params.check()
    params.check_steps(len(config.world.handrails))
    # The plant state, for the hardstop count (climb_report)
    return run_experiment("climb", config, out, script=lambda h: ClimbScript(h, params),
                          analyse=analyse, end_time=end_time, record_html=record_html,
                          extra_series=[("truth_plant_state", config.robodyn_period)])
