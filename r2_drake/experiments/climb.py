"""ARGOS simulated-microgravity climbing (paper IV-A), hand over hand along a handrail run.

The floating robot, offloaded at its ARGOS support, starts with its left gripper on
`handrail_0` and the right leg free. Each step, the reaching leg R and the base leg B:

1. release (not on the first step: R starts free): R's jaws open; the grip lets go and the
   opening jaws' pull on the rail fades (the plant's `GraspLatch`), so the closed chain opens
   gently; the grip's switch (`grasp_latched`) must then read open;
2. lift R's gripper; on R's first step, calibrate its end-effector camera's bias on the base
   handrail (`calibrate`); then reach to the approach pose above the operator's approximate
   place of the next handrail (the map, `grasp_map`, off by `operator_error`): a joint goal to
   the multi-node IK solution (when the pelvis must advance over the new base, the pelvis is
   a second node and both legs' joints are free);
3. visual servo: every `servo_period`, once the tip is still, the camera's next
   `sensor_frames` frames of the handrail (`end_effector_camera`, the calibrated bias removed)
   give its grasp frame, and a Cartesian correction is sent, until the correction is below
   `servo_tolerance`;
4. lower onto the sensed grasp point (no servoing there: it was tried while the legs were
   damping-capped and soft, and did not converge below 1.5-2 mm; the stiff legs now reach
   the point within 1 mm); once the tip has settled, if the camera sees the rail within
   `capture_radius`, close the jaws and soften R (wn 0.5, zeta 1.5): the closing jaws draw
   the tip onto the rail and the grip locks once it is seated (the plant's `GraspLatch`;
   the script waits for the switch);
5. base switch: every leg joint is re-commanded to where it is (the grasp pulled R), R becomes
   RoboDyn's base and strong and stiff, B weak and gravity-compensated, all blended.

The script decides from what R2 senses only: the camera, the joint sensors, the grip's
switch. Where it plans in the world, it uses its estimate of its base (`base_pose`: the start
rail's place on the map, then at every base switch the old estimate carried through the
kinematics of the measured joint angles); the truth measures the run (`climb_analysis`).

Both legs stiff (wn 20, zeta 1.2), base strong (100 N m) and reaching leg weak (20 N m), the
impedance integrators on (diagrams/multiloop_gains.yaml): the paper's settings.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from r2_drake.experiments.camera_frames import CameraFrames
from r2_drake.experiments.climb_analysis import analyse
from r2_drake.experiments.climb_params import LEGS, ClimbParams
from r2_drake.experiments.climb_start import pelvis_target, start_posture
from r2_drake.experiments.experiment import Result, Script, run_experiment
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.model.builder import X_WORLD_ROBOT_BASE
from r2_drake.model.world import grasp_map
from r2_drake.robodyn.dynamics.gravity_scale import limb_of_joint
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from r2_drake.station import StationConfig, load_station_config


@dataclasses.dataclass
class StepRecord:
    """What the script did in one step; the truth at `t_start` and `t_grasp` measures it."""

    leg: str
    rail: str
    t_start: float
    t_grasp: float = float("nan")  # s, the jaws begin to close (the grasp error's instant)
    grasped: bool = False
    finished: bool = False  # grasped and the base switched to it
    corrections: int = 0


class ClimbScript(Script):
    """The supervisor's climb (`run`, step after step) and its records."""

    def __init__(self, harness: ExperimentHarness, params: ClimbParams):
        super().__init__(harness)
        config = harness.station.config
        self.params, self.harness = params, harness
        self.rails = list(harness.station.world.grasp_targets)
        self.map = grasp_map(config.world)  # where the operator says each handrail is
        self.camera = CameraFrames(self.robot)
        self.base = config.robot.base_frame
        self.base_rail = self.start_rail = config.robot.initial_grasp
        self.gripped = {self.base: self.base_rail}  # the rail each gripper took hold of
        self.X_WB = self.map[self.base_rail]  # the base's estimate (module docstring)
        self.steps: list[StepRecord] = []
        self.base_switches = 0
        self.bias: dict[str, np.ndarray] = {}  # each leg's calibrated camera bias [m]
        self._start(config)

    def observe(self, t: float) -> None:
        self.camera.observe()

    # --- geometry -----------------------------------------------------------------------
    @staticmethod
    def tip(leg: str) -> str:
        return f"{leg}/gripper/tip"

    def joints(self, leg: str) -> list[str]:
        return self.robot.joint_names(f"{leg}/joint")

    def base_pose(self) -> RigidTransform:
        """X_WB: the estimate of RoboDyn's base frame in the world (the base gripper, on its
        rail)."""
        return self.X_WB

    def commanded_pose(self, frame: str) -> RigidTransform:
        """X_BF of `frame` at the current commands, on RoboDyn's model rooted at the base."""
        return self.robot.commanded_frame_pose(self.base, frame)

    def measured_pose(self, frame: str) -> RigidTransform:
        """X_BF of `frame` by RoboDyn's kinematics of the measured joint angles."""
        return self.robot.inverse_kinematics(self.base).frame_pose(self.measured_q(), frame)

    # --- set-up -------------------------------------------------------------------------
    def _start(self, config: StationConfig) -> None:
        posture = start_posture(self, config)
        self.harness.station.initialize(self.harness.context, posture)
        base_leg, free_leg = LEGS
        self._set_roles(base=base_leg, reaching=free_leg)

    def _set_roles(self, *, base: str, reaching: str) -> None:
        p, robot = self.params, self.robot
        robot.set_torque_limits({base: p.strong, reaching: p.weak})
        robot.set_gravity_scale({base: p.base_gravity_scale, reaching: 1.0})
        for leg in LEGS:
            robot.set_desired_dynamics([leg], natural_frequency=p.stiff[0],
                                       damping_ratio=p.stiff[1])
        upper = sorted({limb_of_joint(n) for n in self.robot.station.columns("stiffness")}
                       - set(LEGS))
        if upper:
            robot.set_desired_dynamics(upper, natural_frequency=p.upper_body[0],
                                       damping_ratio=p.upper_body[1])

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

    def latched(self, tip: str) -> bool:
        """The grip's switch: `tip`'s gripper is locked on a rail."""
        return self.robot.read_named("grasp_latched")[tip] == 1.0

    # --- sensing --------------------------------------------------------------------------
    def look(self, leg: str, rail: str, frames: int):
        """Waits for `frames` new frames of `leg`'s camera (the tip still over them) and
        returns their reading of `rail`'s X_TG (bias not removed); None (and `message`) when
        the camera sees another rail or none."""
        tip, start = self.tip(leg), self.robot.time
        deadline = start + (frames + 2) / self.harness.station.config.plant.camera.frame_rate
        yield lambda t: len(self.camera.since(tip, start)) >= frames or t >= deadline
        seen = self.camera.since(tip, start)[-frames:]
        targets = {self.rails[f.target] for f in seen}
        if len(seen) < frames or targets != {rail}:
            self.message = (f"{leg}'s camera saw {sorted(targets) or 'no handrail'} in "
                            f"{len(seen)} of {frames} frames, not {rail}")
            return None
        return CameraFrames.reading(seen)

    def calibrate(self, leg: str, rail: str, X_BG: RigidTransform):
        """Estimate `leg`'s camera bias on `rail`, whose grasp frame the robot knows in its
        base frame (X_BG: the base rail's is the base frame; a rail the leg just let go of is
        where its tip held it): the camera's reading of it against its place from the tip by
        the kinematics of the MEASURED joint angles (RoboDyn's model). A hand-eye calibration
        on a target at a known place, as a real robot's. False if it failed."""
        X_TG = yield from self.look(leg, rail, self.params.calibration_frames)
        if X_TG is None:
            return False
        X_TG_known = self.measured_pose(self.tip(leg)).inverse() @ X_BG
        self.bias[leg] = X_TG.translation() - X_TG_known.translation()
        return True

    def measured_q(self) -> np.ndarray:
        """RoboDyn's joint vector: the commands, with the measured link angles where the
        drives sense them (the series-elastic joints: every leg joint)."""
        names = self.robot.joint_names()
        q = self.robot.read("position_command")
        for name, value in self.robot.read_named("position_measured").items():
            if name in names:
                q[names.index(name)] = value
        return q

    def sensed_grasp(self, leg: str, rail: str):
        """The grasp frame as the camera sees it (bias calibrated out), in the world through
        the COMMANDED tip: X_W_T,cmd X_T_G,sensed (the camera measures X_T_G); None if it
        does not see `rail`."""
        X_TG = yield from self.look(leg, rail, self.params.sensor_frames)
        if X_TG is None:
            return None
        X_TG_sensed = RigidTransform(X_TG.rotation(), X_TG.translation() - self.bias[leg])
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
        record = StepRecord(reaching, rail, self.robot.time)
        self.steps.append(record)
        # The rail to calibrate the camera on: the base rail, or the one R lets go of, where
        # its tip holds it now (the lifted camera sees it below; the base rail is out of view).
        target = (self.gripped[tip], self.measured_pose(tip)) if release else \
            (self.base_rail, RigidTransform())
        goal = self.jaws(reaching, p.jaw_open)  # the grip lets go as the jaws open
        yield self.wait_for(goal)
        if release and self.latched(tip):
            self.message = f"{reaching}'s grip did not let go with its jaws open"
            return False
        up = RigidTransform([0.0, 0.0, p.lift_height])
        goal = self.cartesian({tip: up @ self.base_pose() @ self.commanded_pose(tip)},
                              self.joints(reaching), p.lift_duration)
        yield self.wait_for(goal)
        if not self.succeeded(goal):
            return False
        if reaching not in self.bias:
            yield p.calibration_wait  # still, then the frames are read
            if not (yield from self.calibrate(reaching, *target)):
                return False
        # Reach over the operator's approximate place (and bring the pelvis over the base).
        approach = RigidTransform([0.0, 0.0, p.approach_height])
        targets = {tip: approach @ RigidTransform(p.operator_error) @ self.map[rail]}
        free = self.joints(reaching)
        X_Wr_target, d = pelvis_target(self, self.base_pose(), self.base_rail, rail)
        X_Wr = self.base_pose() @ self.measured_pose("r2/robot_world")
        turn = (RollPitchYaw(X_Wr.rotation()).yaw_angle()
                - RollPitchYaw(X_Wr_target.rotation()).yaw_angle())
        if abs((X_Wr.translation() - X_Wr_target.translation()) @ d) > 0.01 or \
                abs(turn) > 0.01:
            targets["r2/robot_base"] = X_Wr_target @ X_WORLD_ROBOT_BASE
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
        """Every `servo_period` the camera sees the rail and `leg`'s tip is sent to `offset`
        from the sensed grasp frame, until the correction is below `tolerance`. Returns the
        last sensed grasp frame (world), None (and `message`) if a correction failed."""
        p, tip = self.params, self.tip(leg)
        for _ in range(p.servo_max_corrections):
            yield p.servo_period
            yield from self.settle(tip)
            X_WG_sensed = yield from self.sensed_grasp(leg, rail)
            if X_WG_sensed is None:
                return None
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
            before = self.measured_pose(tip).translation()
            yield p.settle_period
            if np.linalg.norm(self.measured_pose(tip).translation() - before) < \
                    p.settle_tolerance:
                return

    def grasp(self, record: StepRecord, reaching: str, base: str, rail: str):
        p, tip = self.params, self.tip(reaching)
        record.t_grasp = self.robot.time
        X_TG = yield from self.look(reaching, rail, p.sensor_frames)
        if X_TG is None:
            return False
        distance = float(np.linalg.norm(X_TG.translation() - self.bias[reaching]))
        if distance > p.capture_radius:
            self.message = (f"{reaching}'s camera sees {rail} {distance:.4f} m from its tip "
                            f"(capture radius {p.capture_radius} m)")
            return False
        # Close and soften: the jaws draw the tip onto the rail, the soft leg yields.
        self.robot.set_desired_dynamics([reaching], natural_frequency=p.soft[0],
                                        damping_ratio=p.soft[1])
        goal = self.jaws(reaching, p.jaw_contact)  # the plates come up to the bar
        deadline = self.robot.time + p.seat_timeout
        yield lambda t: t >= deadline or self.latched(tip)
        if not self.latched(tip):
            self.message = f"{reaching} did not seat on {rail} within {p.seat_timeout} s"
            return False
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
        self.X_WB = self.base_pose() @ self.measured_pose(tip)  # carried to the new base
        self.base, self.base_rail = tip, rail
        self.gripped[tip] = rail
        self.robot.set_base(tip)
        self.base_switches += 1
        self._set_roles(base=reaching, reaching=base)
        yield p.blend_wait
        record.finished = True
        return True

    def progress(self) -> tuple[int, int]:
        return sum(s.finished for s in self.steps), self.params.steps


def run(*, params: ClimbParams | None = None, out: Path, end_time: float = 150.0,
        config: StationConfig | None = None, record_html: bool = True) -> Result:
    """Run the climb; writes DIR/climb.{html,mcap}, plots and summary.json."""
    params = params or ClimbParams()
    config = config or load_station_config(params.station)
    params.check()
    params.check_steps(len(config.world.handrails))
    # The plant state, for the hardstop count (climb_analysis)
    return run_experiment("climb", config, out, script=lambda harness: ClimbScript(harness, params),
                          analyse=analyse, end_time=end_time, record_html=record_html,
                          extra_series=[("truth_plant_state", config.robodyn_period)])
