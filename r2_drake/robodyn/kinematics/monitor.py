"""TrajectoryMonitor: the gateway for commands, progress records and the deviation replan.

.. pydrake_system::

    name: TrajectoryMonitor
    input_ports:
    - command (optional)
    - trajectory_progress
    - position_command
    - position_measured (optional)
    - stiffness (optional)
    - torque_limit (optional)
    - contact_residual (optional)
    - joint_fault (optional)
    output_ports:
    - trajectory_request
    - monitor_status
    - deviation_ratio

Paper III-A. Commands (joint goals, Cartesian goals, breadcrumbs, multi-step `Plan`s) come
through the Python API (`submit`, `submit_joint_goal`, ..., `resume`; scripts call it on the
monitor's context between `AdvanceTo` calls) or the `command` input (a list of
`MonitorCommand`, each acted on once). A bad command raises ValueError naming the field (on
the port: recorded as refused); either way nothing changes. Goals are sent one at a time on
`trajectory_request` to the TrajectoryManager, whose `trajectory_progress` marks them done;
the records, queue and plan resumption: `goal_queue`.

Every `period`, while a goal is running, for each monitored joint i (order
`monitored_joints`, the order of the `position_measured`, `stiffness` and `torque_limit`
inputs; `position_command` is in the manager's order):

    |q_measured_i - q_command_i| * k_i * scale > torque_limit_i   =>   replan

and, with `residual_ratio` > 0 and the `contact_residual` input connected (the torque the
rigid model cannot explain, `ContactResidual`, monitored order; N m):

    |contact_residual_i| > residual_ratio * torque_limit_i        =>   replan

The first is the paper's; the second sees a contact at its first tick instead of once the
error has grown (the goal's message names which detector saw each joint). Both checks:
`deviation_check`.

On a replan the offending joints get a rapid trajectory from their command to the measured
position (a smooth release of force on the obstacle), the other joints stop smoothly; the
goal is `interrupted`, its plan remembers the step, and the monitor holds (`halted`) until a
new command or `resume(plan_id)`, which re-runs the plan from the interrupted step. Which
joints are released (`release_ratio`) and how the release follows the measurement out of the
deviation for `release_track_time` (`release_update`): `release`. Status
(records, queue, events) is the `monitor_status` output (a `MonitorStatus`); events are also
logged (logger `r2_drake.robodyn.kinematics.monitor`); `deviation_ratio` is the left side over
the right, per monitored joint (1 = threshold). Unconnected `stiffness`/`torque_limit` take the
configured values; with `position_measured` unconnected nothing is monitored.

`joint_fault` (optional, per monitored joint): the drives' latched fault codes; a new one
is recorded and, for an open bridge while a goal runs, stops the goal: `fault_stop`.

This module is the system itself (params, ports, the update, the status output); it reads
the inputs and hands their values to those helpers, which hold no state of their own.
"""

import dataclasses
import logging
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.errors import ConfigError
from r2_drake.robodyn.kinematics.deviation_check import DeviationCheck
from r2_drake.robodyn.kinematics.fault_stop import FaultStop
from r2_drake.robodyn.kinematics.goal_queue import GoalQueue
from r2_drake.robodyn.kinematics.goals import (
    BreadcrumbGoal,
    CartesianGoal,
    CommandSpec,
    JointGoal,
    ManagerProgress,
    ManagerRequest,
    Plan,
)
from r2_drake.robodyn.kinematics.inverse_kinematics import as_node
from r2_drake.robodyn.kinematics.records import MonitorCommand, MonitorStatus, Resume
from r2_drake.robodyn.kinematics.release import DeviationRelease
from r2_drake.robodyn.validation import require_in_range, require_positive

_LOG = logging.getLogger(__name__)


@dataclasses.dataclass
class TrajectoryMonitorParams:
    period: float = 0.02  # s, RoboDyn's update period (50 Hz)
    scale: float = 1.0  # unitless, the paper's deviation scaling factor
    monitored_joints: list[str] = dataclasses.field(default_factory=list)  # []: all joints
    # Used when the input is unconnected; one entry shared or one per monitored joint:
    stiffness: list[float] = dataclasses.field(default_factory=lambda: [100.0])  # N m/rad
    torque_limit: list[float] = dataclasses.field(default_factory=lambda: [10.0])  # N m
    max_events: int = 200  # count, the events kept in the status (all are logged)
    # The release: joints over this fraction of the threshold are released too, (0, 1]:
    release_ratio: float = 0.5  # unitless, deviation ratio (1 = the threshold)
    release_track_time: float = 0.5  # s, the release targets follow the measurement; 0: not
    release_tolerance: float = 2e-4  # rad, a move out of the deviation that re-targets
    # The torque-residual detector: replan when |contact_residual| > this x torque_limit;
    # 0: off (the paper's monitor only), >= 0:
    residual_ratio: float = 0.0  # unitless
    # Limbs (name prefixes, e.g. "r2/left_arm") whose joints it watches; []: every one;
    # limbs the variant lacks are skipped.
    residual_limbs: list[str] = dataclasses.field(default_factory=list)

    def check(self) -> None:
        """ConfigError naming the field; the joint names are checked against the model when
        the monitor is built (`monitored_joints`, per-joint list lengths)."""
        require_positive("period", self.period)
        require_positive("scale", self.scale)
        require_positive("release_ratio", self.release_ratio)
        require_in_range("release_ratio", self.release_ratio, 0.0, 1.0)
        require_in_range("release_track_time", self.release_track_time, 0.0, math.inf)
        require_in_range("release_tolerance", self.release_tolerance, 0.0, math.inf)
        require_in_range("residual_ratio", self.residual_ratio, 0.0, math.inf)
        require_positive("stiffness", self.stiffness)
        require_positive("torque_limit", self.torque_limit)
        if not isinstance(self.max_events, int) or self.max_events < 1:
            raise ConfigError(f"max_events = {self.max_events!r}; allowed: int >= 1")


class TrajectoryMonitor(LeafSystem):
    """RoboDyn's Trajectory Monitor for a manager's `spec` (`TrajectoryManager.command_spec`)."""

    def __init__(self, spec: CommandSpec, params: TrajectoryMonitorParams | None = None):
        super().__init__()
        self._params = params = params or TrajectoryMonitorParams()
        params.check()
        monitored = tuple(params.monitored_joints) or spec.joint_names
        unknown = [name for name in monitored if name not in spec.joint_names]
        if unknown:
            raise ValueError(f"monitored_joints {unknown} are unknown; allowed: "
                             f"{list(spec.joint_names)}")
        self._monitored = monitored
        self._index = np.array([spec.joint_names.index(n) for n in monitored], dtype=int)
        self._queue = GoalQueue(spec, self._event)
        self._quiet_queue = GoalQueue(spec, self._record_event)  # for outputs: no log lines
        self._release = DeviationRelease(params, monitored, self._index)
        self._fault_stop = FaultStop(monitored, self._release, self._queue.stop_goal,
                                     self._event)
        self._deviation = DeviationCheck(params, monitored, self._release,
                                         self._queue.stop_goal, self._event)
        m, n = len(monitored), len(spec.joint_names)
        self._status = self.DeclareAbstractState(
            AbstractValue.Make(MonitorStatus(deviation_ratio=np.zeros(m))))
        self._command_port = self.DeclareAbstractInputPort(
            "command", AbstractValue.Make([]))
        self._progress_port = self.DeclareAbstractInputPort(
            "trajectory_progress", AbstractValue.Make(ManagerProgress(0, "idle")))
        self._position_command_port = self.DeclareVectorInputPort("position_command", n)
        self._position_measured_port = self.DeclareVectorInputPort("position_measured", m)
        self._stiffness_port = self.DeclareVectorInputPort("stiffness", m)
        self._torque_limit_port = self.DeclareVectorInputPort("torque_limit", m)
        self._residual_port = self.DeclareVectorInputPort("contact_residual", m)
        self._joint_fault_port = self.DeclareVectorInputPort("joint_fault", m)
        self.DeclarePeriodicUnrestrictedUpdateEvent(params.period, 0.0, self._update)
        self._taken = self.DeclareCacheEntry(
            description="the status with the command input's new commands taken",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(MonitorStatus()).Clone,
                calc=lambda c, v: v.set_value(self._take_commands(
                    self._queue_status(c), c, self._quiet_queue))),
            prerequisites_of_calc={self.abstract_state_ticket(self._status),
                                   self._command_port.ticket()})
        state = {self._taken.ticket()}
        self._request_port = self.DeclareAbstractOutputPort(
            "trajectory_request", lambda: AbstractValue.Make(ManagerRequest(0, "none")),
            lambda c, o: o.set_value(self.status(c).request), state)
        self._status_port = self.DeclareAbstractOutputPort(
            "monitor_status", lambda: AbstractValue.Make(MonitorStatus()),
            lambda c, o: o.set_value(self.status(c)), state)
        self._ratio_port = self.DeclareVectorOutputPort(
            "deviation_ratio", m,
            lambda c, o: o.SetFromVector(self.status(c).deviation_ratio), state)

    # ---- Python API (scripts; call between AdvanceTo with the monitor's context) ----------
    def status(self, context) -> MonitorStatus:
        """The records, with the commands on the `command` input already taken: a command
        takes effect the moment it arrives, as a call of the Python API would."""
        return self._taken.Eval(context)

    def _queue_status(self, context) -> MonitorStatus:
        return context.get_abstract_state(self._status).get_value()

    def monitored_joints(self) -> tuple[str, ...]:
        return self._monitored

    def submit(self, context, command, interrupt: bool = True) -> int:
        """Submits a goal (returns its goal id) or a Plan (returns its plan id). With
        `interrupt`, the running goal is interrupted and this one starts at the next tick;
        otherwise it is queued. ValueError (nothing changes) if the command is bad."""
        status, ident = self._queue.submit(self._queue_status(context), command,
                                           context.get_time(), interrupt)
        self._set(context, status)
        return ident

    def submit_joint_goal(self, context, positions, duration=None, **kwargs) -> int:
        return self.submit(context, JointGoal(dict(positions), duration, **kwargs))

    def submit_cartesian_goal(self, context, nodes, free_joints, base=None,
                              duration=None) -> int:
        """nodes: IkNode or (frame, RigidTransform[, axes]) tuples."""
        nodes = tuple(as_node(n) for n in nodes)
        return self.submit(context, CartesianGoal(nodes, tuple(free_joints), base, duration))

    def submit_breadcrumbs(self, context, joint_names, times, positions, velocities=None,
                           accelerations=None) -> int:
        return self.submit(context, BreadcrumbGoal(tuple(joint_names), tuple(times),
                                                   positions, velocities, accelerations))

    def submit_plan(self, context, steps, name: str = "") -> int:
        return self.submit(context, Plan(tuple(steps), name))

    def resume(self, context, plan_id: int, interrupt: bool = True) -> int:
        """Re-runs an interrupted or failed plan from its interrupted step; returns the new
        goal id of that step."""
        status, ident = self._queue.resume(self._queue_status(context), plan_id,
                                           context.get_time(), interrupt)
        self._set(context, status)
        return ident

    # ---- bookkeeping -----------------------------------------------------------------------
    def _set(self, context, status):
        context.get_mutable_abstract_state(self._status).set_value(status)

    def _event(self, status, t, text, level=logging.INFO):
        _LOG.log(level, f"t = {t:.3f} s: {text}")
        return self._record_event(status, t, text)

    def _record_event(self, status, t, text, level=logging.INFO):
        events = (*status.events, f"t = {t:.3f} s: {text}")[-self._params.max_events:]
        return dataclasses.replace(status, events=events)

    # ---- the 50 Hz update ------------------------------------------------------------------
    def _update(self, context, state):
        t = context.get_time()
        status = self._take_commands(self._queue_status(context), context, self._queue)
        progress = self._progress_port.Eval(context)
        status = self._follow(status, progress, t)
        running = (status.active is not None and progress.request_id ==
                   status.request.request_id and progress.state == "running")
        if self._joint_fault_port.HasValue(context):
            status, stopped = self._fault_stop.check(
                status, t, self._joint_fault_port.Eval(context),
                _optional(self._position_measured_port, context), self._command(context),
                running)
            running = running and not stopped
        if running and self._position_measured_port.HasValue(context):
            status = self._deviation.check(status, t, *self._deviation_inputs(context))
        elif status.release_request is not None and \
                self._position_measured_port.HasValue(context) and \
                self._release.tracking(status, t):
            status = self._release.track(status, self._position_measured_port.Eval(context))
        state.get_mutable_abstract_state(self._status).set_value(
            self._queue.dispatch(status, t))

    def _command(self, context):
        return self._position_command_port.Eval(context)[self._index]  # monitored order

    def _deviation_inputs(self, context):
        """`DeviationCheck.check`'s inputs; the optional ones None when unconnected (the
        residual also when not watched, so it is not computed for nothing)."""
        residual = (_optional(self._residual_port, context)
                    if self._deviation.watches_residual else None)
        return (self._position_measured_port.Eval(context), self._command(context), residual,
                _optional(self._stiffness_port, context),
                _optional(self._torque_limit_port, context))

    def _take_commands(self, status, context, queue: GoalQueue):
        """`status` with the `command` input's new commands taken by `queue` (a refused one
        recorded as an event)."""
        if not self._command_port.HasValue(context):
            return status
        t = context.get_time()
        for command in self._command_port.Eval(context):
            if not isinstance(command, MonitorCommand) or command.command_id <= \
                    status.last_command_id:
                continue
            status = dataclasses.replace(status, last_command_id=command.command_id)
            try:
                if isinstance(command.content, Resume):
                    status, _ = queue.resume(status, command.content.plan_id, t,
                                             command.interrupt)
                else:
                    status, _ = queue.submit(status, command.content, t, command.interrupt)
            except ValueError as error:
                status = queue.event(status, t, f"command {command.command_id} refused: "
                                                f"{error}", logging.ERROR)
        return status

    def _follow(self, status, progress: ManagerProgress, t):
        """Advances the records from the manager's progress on our last request."""
        if progress.request_id != status.request.request_id:
            return status
        if self._release.done(status, progress, t):
            status = self._event(status, t, f"release done ({status.release_updates} "
                                            "re-targets); holding the measured posture")
            return dataclasses.replace(status, release_request=None)
        if status.active is None:
            return status
        record = status.goal(status.active)
        if progress.state == "running" and math.isnan(record.started):
            return status.with_goal(dataclasses.replace(record, started=progress.started))
        if progress.state == "failed":
            status = self._queue.stop_goal(
                status, t, "failed", progress.message,
                (progress.position_residual, progress.rotation_residual))
            return dataclasses.replace(status, halted=True)
        if progress.state != "done":
            return status
        status = status.with_goal(dataclasses.replace(
            record, state="done", started=progress.started, finished=progress.finished))
        status = self._event(status, t, f"goal {record.goal_id} done")
        if record.plan_id is not None:
            plan = status.plan(record.plan_id)
            if record.step == len(plan.plan.steps) - 1:
                status = status.with_plan(dataclasses.replace(plan, state="done",
                                                              interrupted_step=None))
                status = self._event(status, t, f"plan {plan.plan_id} done")
        return dataclasses.replace(status, active=None)

    # ---- ports ------------------------------------------------------------------------------
    def get_command_input_port(self):
        return self._command_port

    def get_trajectory_progress_input_port(self):
        return self._progress_port

    def get_position_command_input_port(self):
        return self._position_command_port

    def get_position_measured_input_port(self):
        return self._position_measured_port

    def get_stiffness_input_port(self):
        return self._stiffness_port

    def get_torque_limit_input_port(self):
        return self._torque_limit_port

    def get_contact_residual_input_port(self):
        return self._residual_port

    def get_joint_fault_input_port(self):
        return self._joint_fault_port

    def get_trajectory_request_output_port(self):
        return self._request_port

    def get_monitor_status_output_port(self):
        return self._status_port

    def get_deviation_ratio_output_port(self):
        return self._ratio_port


def _optional(port, context):
    """The value of an optional input port, or None when it is unconnected."""
    return port.Eval(context) if port.HasValue(context) else None
