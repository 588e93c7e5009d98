"""Supervisor: the paper's supervisory-controller layer (Fig. 3) over a running station.

What an experiment asks of the robot goes through here: goals to the Trajectory Monitor
(joint, Cartesian, breadcrumbs, plans) and dynamics targets to RoboDyn (natural frequency
and damping ratio, torque limits, gravity scale, base, contact wrench), all as commands on
the station's `monitor_command` and `dynamics_command` inputs (through a `CommandSender` in
the caller's diagram), and what the robot senses, read from the station's outputs. Like a
script on the real brainstem, it acts between simulator steps (`root_context` is the
context of the diagram that holds the station); a command takes effect at once, a goal
starts at RoboDyn's next tick. Each command is checked before it is sent: a bad one raises
ValueError naming the field, and nothing is sent. It reads no ground truth (`truth_` ports
are refused): what acts on or measures the world is `r2_drake.station.world.World`.
"""

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import Diagram, DiagramBuilder

from r2_drake.robodyn.dynamics.dynamics_commands import (
    SetBase,
    SetContactWrench,
    SetDesiredDynamics,
    SetGravityScale,
    SetTorqueLimits,
)
from r2_drake.robodyn.kinematics.goal_queue import GoalQueue
from r2_drake.robodyn.kinematics.goals import BreadcrumbGoal, CartesianGoal, JointGoal, Plan
from r2_drake.robodyn.kinematics.inverse_kinematics import InverseKinematics, as_node
from r2_drake.robodyn.kinematics.records import GoalRecord, MonitorStatus, Resume
from r2_drake.station.builder import Station, add_station
from r2_drake.station.command_sender import CommandSender, add_command_sender

TRUTH_PREFIX = "truth_"


class Supervisor:
    def __init__(self, station: Station, sender: CommandSender, root_context):
        if station.robodyn is None:
            raise ValueError("Supervisor: the station has drive_commands 'external' (no "
                             "RoboDyn to supervise); build it with drive_commands: robodyn")
        self.station, self.root_context = station, root_context
        self._sender = sender
        self._sender_context = sender.GetMyMutableContextFromRoot(root_context)
        robodyn = station.robodyn
        self._manager, self._commands = robodyn.manager, robodyn.commands
        # The monitor's own queue rules on a copy of its records: a command is checked, and
        # its goal id known, before it is sent.
        self._queue = GoalQueue(self._manager.command_spec(),
                                lambda status, t, text, level=None: status)

    @property
    def time(self) -> float:
        return self.root_context.get_time()

    # --- reading ------------------------------------------------------------------------
    def read(self, port: str) -> np.ndarray:
        """The station's output `port` now (a copy; names: `Station.columns(port)`)."""
        self._check_sensed(port)
        return self.station.read(self.root_context, port)

    def read_named(self, port: str) -> dict[str, float]:
        """`read(port)` by column name."""
        self._check_sensed(port)
        return self.station.read_named(self.root_context, port)

    @staticmethod
    def _check_sensed(port: str) -> None:
        if port.startswith(TRUTH_PREFIX):
            raise ValueError(f"read({port!r}): the simulator's ground truth is for metrics "
                             "and tests (World, the harness's recorders), not for the "
                             "supervisor")

    def joint_names(self, prefix: str = "") -> list[str]:
        """RoboDyn's joints (its order), those starting with `prefix` if given."""
        return [n for n in self._manager.joint_names() if n.startswith(prefix)]

    def inverse_kinematics(self, base: str) -> InverseKinematics:
        """RoboDyn's IK on its model rooted at `base` (for planning; nothing is sent)."""
        return self._manager.inverse_kinematics(base)

    def commanded_frame_pose(self, base: str, frame: str) -> RigidTransform:
        """X_BF of `frame` at the current position commands, on RoboDyn's model at `base`."""
        return self.inverse_kinematics(base).frame_pose(self.read("position_command"), frame)

    def status(self) -> MonitorStatus:
        """The monitor's records (`monitor_status`), with what was sent already taken."""
        return self.station.port("monitor_status").Eval(
            self.station.diagram.GetMyContextFromRoot(self.root_context))

    def goal(self, goal_id: int) -> GoalRecord:
        return self.status().goal(goal_id)

    def goal_finished(self, goal_id: int) -> bool:
        """True once the goal has ended: done, interrupted or failed."""
        return self.goal(goal_id).state in ("done", "interrupted", "failed")

    # --- commanding ---------------------------------------------------------------------
    def submit(self, command, interrupt: bool = True) -> int:
        """Any monitor command (a goal or a `Plan`); returns its goal or plan id."""
        _, ident = self._queue.submit(self.status(), command, self.time, interrupt)
        self._sender.send_monitor(self._sender_context, command, interrupt)
        return ident

    def resume(self, plan_id: int, interrupt: bool = True) -> int:
        """Re-runs an interrupted or failed plan from its interrupted step; returns the new
        goal id of that step."""
        _, ident = self._queue.resume(self.status(), plan_id, self.time, interrupt)
        self._sender.send_monitor(self._sender_context, Resume(plan_id), interrupt)
        return ident

    def submit_joint_goal(self, positions: dict[str, float], duration=None, **kwargs) -> int:
        return self.submit(JointGoal(dict(positions), duration, **kwargs))

    def submit_offset_goal(self, offsets: dict[str, float], duration: float) -> int:
        """A joint goal to the current commands plus `offsets` [rad]; returns its id."""
        start = dict(zip(self._manager.joint_names(), self.read("position_command"),
                         strict=True))
        return self.submit_joint_goal(
            {name: start[name] + offset for name, offset in offsets.items()}, duration)

    def submit_cartesian_goal(self, nodes, free_joints, base=None, duration=None) -> int:
        """nodes: IkNode or (frame, RigidTransform[, axes]) tuples."""
        return self.submit(CartesianGoal(tuple(as_node(n) for n in nodes), tuple(free_joints),
                                         base, duration))

    def submit_breadcrumbs(self, joint_names, times, positions, velocities=None,
                           accelerations=None) -> int:
        return self.submit(BreadcrumbGoal(tuple(joint_names), tuple(times), positions,
                                          velocities, accelerations))

    def submit_plan(self, steps, name: str = "") -> int:
        """Goals run one after the other; `resume` re-runs an interrupted one."""
        return self.submit(Plan(tuple(steps), name))

    def set_desired_dynamics(self, limbs, *, natural_frequency: float,
                             damping_ratio: float) -> None:
        self._send_dynamics(SetDesiredDynamics(tuple(limbs), natural_frequency, damping_ratio))

    def set_torque_limits(self, limits: dict[str, float]) -> None:
        self._send_dynamics(SetTorqueLimits(dict(limits)))

    def set_gravity_scale(self, scales: dict[str, float]) -> None:
        self._send_dynamics(SetGravityScale(dict(scales)))

    def set_base(self, base: str) -> None:
        self._send_dynamics(SetBase(base))

    def set_contact_wrench(self, wrench) -> None:
        self._send_dynamics(SetContactWrench(tuple(np.asarray(wrench, dtype=float)
                                                   .reshape(-1))))

    def _send_dynamics(self, content) -> None:
        self._commands.check(content)
        self._sender.send_dynamics(self._sender_context, content)


def build_supervised_station(config) -> tuple[Diagram, Station, CommandSender]:
    """The station and a CommandSender wired to its command inputs, as the root diagram: a
    `Supervisor(station, sender, context)` then commands it (`Station.simulator(diagram)`
    starts it)."""
    builder = DiagramBuilder()
    station = add_station(builder, config)
    sender = add_command_sender(builder, station)
    diagram = builder.Build()
    diagram.set_name(f"{config.name}_supervised")
    return diagram, station, sender
