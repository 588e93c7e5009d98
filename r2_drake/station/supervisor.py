"""Supervisor: the paper's supervisory-controller layer (Fig. 3) over a running station.

Everything an experiment does to the robot goes through here: goals to the Trajectory
Monitor (joint, Cartesian, breadcrumbs, plans), dynamics targets to RoboDyn (natural frequency
and damping ratio, torque limits, gravity scale, base, contact wrench), grasps, and reading
the station's ports. Like a script on the real brainstem, it acts between simulator steps
on the station's context (`root_context` is the context of the diagram that holds the
station); goals take effect at RoboDyn's next tick.
"""

import numpy as np
from pydrake.math import RigidTransform

from r2_drake.robodyn.kinematics.inverse_kinematics import InverseKinematics
from r2_drake.robodyn.kinematics.records import GoalRecord, MonitorStatus
from r2_drake.station.builder import Station
from r2_drake.station.fault_api import StationFaults


class Supervisor:
    def __init__(self, station: Station, root_context):
        self.station, self.root_context = station, root_context
        brainstem = station.brainstem
        self._monitor, self._manager = brainstem.monitor, brainstem.manager
        self._commands = brainstem.commands
        self._monitor_context = self._monitor.GetMyMutableContextFromRoot(root_context)
        self._commands_context = self._commands.GetMyMutableContextFromRoot(root_context)
        self._plant, self._r2 = station.plant, station.side.r2
        self._plant_context = self._plant.GetMyMutableContextFromRoot(root_context)
        self._welds = station.side.welds
        self._faults = StationFaults(station, root_context)

    @property
    def time(self) -> float:
        return self.root_context.get_time()

    # --- reading ------------------------------------------------------------------------
    def read(self, port: str) -> np.ndarray:
        """The station's output `port` now (a copy; names: `Station.columns(port)`)."""
        return np.array(self.station.port(port).Eval(
            self.station.diagram.GetMyContextFromRoot(self.root_context)), copy=True)

    def read_named(self, port: str) -> dict[str, float]:
        """`read(port)` by column name."""
        return dict(zip(self.station.columns(port), map(float, self.read(port)), strict=True))

    def ground_truth(self):
        """(plant, its context): the simulated world as it is, for scoring an experiment
        (true tip positions, contact forces), never for control."""
        return self._plant, self._plant_context

    def joint_names(self, prefix: str = "") -> list[str]:
        """RoboDyn's joints (its order), those starting with `prefix` if given."""
        return [n for n in self._manager.joint_names() if n.startswith(prefix)]

    def frame_pose(self, frame: str) -> RigidTransform:
        """X_WF of one of R2's frames in the (true) plant."""
        return self._plant.GetFrameByName(frame, self._r2).CalcPoseInWorld(self._plant_context)

    def grasp_target_pose(self, target: str) -> RigidTransform:
        """X_WG of a grasp target's `grasp` frame (a handrail of the world)."""
        instance = self._plant.GetModelInstanceByName(
            self.station.side.world.grasp_targets[target])
        return self._plant.GetFrameByName("grasp", instance).CalcPoseInWorld(
            self._plant_context)

    def inverse_kinematics(self, base: str) -> InverseKinematics:
        """RoboDyn's IK on its model rooted at `base` (for planning; nothing is sent)."""
        return self._manager.inverse_kinematics(base)

    def commanded_frame_pose(self, base: str, frame: str) -> RigidTransform:
        """X_BF of `frame` at the current position commands, on RoboDyn's model at `base`."""
        return self.inverse_kinematics(base).frame_pose(self.read("position_command"), frame)

    def status(self) -> MonitorStatus:
        return self._monitor.status(self._monitor_context)

    def goal(self, goal_id: int) -> GoalRecord:
        return self.status().goal(goal_id)

    def goal_finished(self, goal_id: int) -> bool:
        """True once the goal has ended: done, interrupted or failed."""
        return self.goal(goal_id).state in ("done", "interrupted", "failed")

    # --- commanding ---------------------------------------------------------------------
    def submit_joint_goal(self, positions: dict[str, float], duration=None, **kwargs) -> int:
        return self._monitor.submit_joint_goal(self._monitor_context, positions, duration,
                                               **kwargs)

    def submit_offset_goal(self, offsets: dict[str, float], duration: float) -> int:
        """A joint goal to the current commands plus `offsets` [rad]; returns its id."""
        start = dict(zip(self._manager.joint_names(), self.read("position_command"),
                         strict=True))
        return self.submit_joint_goal(
            {name: start[name] + offset for name, offset in offsets.items()}, duration)

    def submit_cartesian_goal(self, nodes, free_joints, base=None, duration=None) -> int:
        return self._monitor.submit_cartesian_goal(self._monitor_context, nodes, free_joints,
                                                   base, duration)

    def submit_breadcrumbs(self, joint_names, times, positions, velocities=None,
                           accelerations=None) -> int:
        return self._monitor.submit_breadcrumbs(self._monitor_context, joint_names, times,
                                                positions, velocities, accelerations)

    def submit_plan(self, steps, name: str = "") -> int:
        """Goals run one after the other; `resume` re-runs an interrupted one."""
        return self._monitor.submit_plan(self._monitor_context, steps, name)

    def submit(self, command, interrupt: bool = True) -> int:
        """Any monitor command (a goal or a `Plan`)."""
        return self._monitor.submit(self._monitor_context, command, interrupt)

    def resume(self, plan_id: int, interrupt: bool = True) -> int:
        return self._monitor.resume(self._monitor_context, plan_id, interrupt)

    def set_desired_dynamics(self, limbs, *, natural_frequency: float,
                             damping_ratio: float) -> None:
        self._commands.set_desired_dynamics(self._commands_context, limbs,
                                            natural_frequency=natural_frequency,
                                            damping_ratio=damping_ratio)

    def set_torque_limits(self, limits: dict[str, float]) -> None:
        self._commands.set_torque_limits(self._commands_context, limits)

    def set_gravity_scale(self, scales: dict[str, float]) -> None:
        self._commands.set_gravity_scale(self._commands_context, scales)

    def set_base(self, base: str) -> None:
        self._commands.set_base(self._commands_context, base)

    def set_contact_wrench(self, wrench) -> None:
        self._commands.set_contact_wrench(self._commands_context, wrench)

    # --- grasping -----------------------------------------------------------------------
    def grasp(self, gripper: str, target: str | None) -> None:
        """Weld `gripper` to `target` (None: release it)."""
        self._welds.set_grasp(self._plant, self._plant_context, gripper, target)

    def set_capture(self, gripper: str, target: str, closure: float) -> None:
        """The closing jaws' pull on `target`, from 0 (open) to 1 (closed)."""
        self._welds.set_capture(self._plant, self._plant_context, gripper, target, closure)

    def tap(self, start: float) -> None:
        """The person taps R2 from time `start` (s); stations with an obstacle only."""
        obstacle = self.station.side.obstacle
        if obstacle is None:
            raise ValueError("tap: the station config has no `obstacle` (the person)")
        obstacle.tap.apply(obstacle.tap.GetMyMutableContextFromRoot(self.root_context), start)

    def held(self) -> dict[str, str | None]:
        """What each gripper holds."""
        return self._welds.held(self._plant, self._plant_context)

    # --- faults (issue 10) ----------------------------------------------------------------
    def inject_fault(self, signal: str, joint: str, kind: str, start: float | None = None,
                     duration: float = 0.0, value: float = 0.0):
        """Injects a fault into the running simulation, as a `faults:` entry would
        (`FaultConfig`: signal, joint (a load cell for load_cell), kind, start [s, default
        now, not before now], duration [s, 0: until cleared], value); returns it. Refused
        (ValueError naming the field, the value and what is allowed) when bad, or when no
        injector carries it: build the station with `fault_injection: true`."""
        return self._faults.inject(signal, joint, kind, self.time if start is None else start,
                                   duration, value, self.time)

    def clear_faults(self) -> None:
        """Removes every fault (the config's and injected ones) from now on; faults the
        drives latched stay latched."""
        self._faults.clear()

    def faults(self):
        """The faults now in the station, config's and injected (`FaultConfig`s)."""
        return self._faults.active()
