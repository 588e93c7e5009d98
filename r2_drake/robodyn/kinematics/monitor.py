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
`trajectory_request` to the TrajectoryManager, whose `trajectory_progress` marks them done.

Every `period`, while a goal is running, for each monitored joint i (order
`monitored_joints`, the order of the `position_measured`, `stiffness` and `torque_limit`
inputs; `position_command` is in the manager's order):

    |q_measured_i - q_command_i| * k_i * scale > torque_limit_i   =>   replan

and, with `residual_ratio` > 0 and the `contact_residual` input connected (the torque the
rigid model cannot explain, `ContactResidual`, monitored order; N m):

    |contact_residual_i| > residual_ratio * torque_limit_i        =>   replan

The first is the paper's; the second sees a contact at its first tick instead of once the
error has grown (the goal's message names which detector saw each joint).

On a replan the offending joints get a rapid trajectory from their command to the measured
position (a smooth release of force on the obstacle), the other joints stop smoothly; the
goal is `interrupted`, its plan remembers the step, and the monitor holds (`halted`) until a
new command or `resume(plan_id)`, which re-runs the plan from the interrupted step. Which
joints are released (`release_ratio`) and how the release follows the measurement out of the
deviation for `release_track_time` (`release_update`): `trajectory_release`. Status
(records, queue, events) is the `monitor_status` output (a `MonitorStatus`); events are also
logged (logger `r2_drake.robodyn.kinematics.monitor`); `deviation_ratio` is the left side over
the right, per monitored joint (1 = threshold). Unconnected `stiffness`/`torque_limit` take the
configured values; with `position_measured` unconnected nothing is monitored.

`joint_fault` (optional, per monitored joint): the drives' latched fault codes; a new one
is recorded and, for an open bridge while a goal runs, stops the goal: `fault_stop`.
"""

import dataclasses
import logging
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from r2_drake.robodyn.kinematics.fault_stop import FaultStop
from r2_drake.robodyn.kinematics.goals import (
    BreadcrumbGoal,
    CartesianGoal,
    CommandSpec,
    JointGoal,
    ManagerProgress,
    ManagerRequest,
    Plan,
    validate,
)
from r2_drake.robodyn.kinematics.inverse_kinematics import AXES, IkNode
from r2_drake.robodyn.kinematics.records import (
    GoalRecord,
    MonitorCommand,
    MonitorStatus,
    PlanRecord,
    Resume,
)
from r2_drake.robodyn.kinematics.release import DeviationRelease
from r2_drake.robodyn.validation import per_joint, require_in_range, require_positive

_LOG = logging.getLogger(__name__)
_KINDS = {JointGoal: "joint", CartesianGoal: "cartesian", BreadcrumbGoal: "breadcrumbs"}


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


class TrajectoryMonitor(LeafSystem):
    """RoboDyn's Trajectory Monitor for a manager's `spec` (`TrajectoryManager.command_spec`)."""

    def __init__(self, spec: CommandSpec, params: TrajectoryMonitorParams | None = None):
        super().__init__()
        self._params = params = params or TrajectoryMonitorParams()
        require_positive("period", params.period)
        require_positive("scale", params.scale)
        require_positive("release_ratio", params.release_ratio)
        require_in_range("release_ratio", params.release_ratio, 0.0, 1.0)
        require_in_range("release_track_time", params.release_track_time, 0.0, math.inf)
        require_in_range("release_tolerance", params.release_tolerance, 0.0, math.inf)
        require_in_range("residual_ratio", params.residual_ratio, 0.0, math.inf)
        if not isinstance(params.max_events, int) or params.max_events < 1:
            raise ValueError(f"max_events = {params.max_events!r}; allowed: int >= 1")
        self._spec = spec
        monitored = tuple(params.monitored_joints) or spec.joint_names
        unknown = [name for name in monitored if name not in spec.joint_names]
        if unknown:
            raise ValueError(f"monitored_joints {unknown} are unknown; allowed: "
                             f"{list(spec.joint_names)}")
        self._monitored = monitored
        self._index = np.array([spec.joint_names.index(n) for n in monitored], dtype=int)
        self._release = DeviationRelease(params, monitored, self._index)
        self._fault_stop = FaultStop(monitored, self._release, self._stop_goal, self._event)
        self._residual_watched = _watched(monitored, params.residual_limbs)
        m, n = len(monitored), len(spec.joint_names)
        self._k_default = require_positive("stiffness", per_joint("stiffness",
                                                                 params.stiffness, m))
        self._tau_default = require_positive("torque_limit", per_joint(
            "torque_limit", params.torque_limit, m))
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
        state = {self.abstract_state_ticket(self._status)}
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
        return context.get_abstract_state(self._status).get_value()

    def monitored_joints(self) -> tuple[str, ...]:
        return self._monitored

    def submit(self, context, command, interrupt: bool = True) -> int:
        """Submits a goal (returns its goal id) or a Plan (returns its plan id). With
        `interrupt`, the running goal is interrupted and this one starts at the next tick;
        otherwise it is queued. ValueError (nothing changes) if the command is bad."""
        validate(command, self._spec)
        status, ident = self._submit(self.status(context), command, context.get_time(),
                                     interrupt)
        self._set(context, status)
        return ident

    def submit_joint_goal(self, context, positions, duration=None, **kwargs) -> int:
        return self.submit(context, JointGoal(dict(positions), duration, **kwargs))

    def submit_cartesian_goal(self, context, nodes, free_joints, base=None,
                              duration=None) -> int:
        """nodes: IkNode or (frame, RigidTransform[, axes]) tuples."""
        nodes = tuple(n if isinstance(n, IkNode) else _node(*n) for n in nodes)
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
        status, ident = self._resume(self.status(context), plan_id, context.get_time(),
                                     interrupt)
        self._set(context, status)
        return ident

    # ---- bookkeeping -----------------------------------------------------------------------
    def _set(self, context, status):
        context.get_mutable_abstract_state(self._status).set_value(status)

    def _event(self, status, t, text, level=logging.INFO):
        line = f"t = {t:.3f} s: {text}"
        _LOG.log(level, line)
        events = (*status.events, line)[-self._params.max_events:]
        return dataclasses.replace(status, events=events)

    def _submit(self, status, command, t, interrupt):
        if isinstance(command, Plan):
            plan_id = len(status.plans) + 1
            first = len(status.goals) + 1
            for k, step in enumerate(command.steps):
                status = status.with_goal(GoalRecord(first + k, _KINDS[type(step)], step,
                                                     submitted=t, plan_id=plan_id, step=k))
            ids = tuple(range(first, first + len(command.steps)))
            status = status.with_plan(PlanRecord(plan_id, command, ids))
            status = self._event(status, t, f"plan {plan_id} {command.name!r} submitted, "
                                            f"{len(ids)} steps (goals {ids[0]}-{ids[-1]})")
            return self._enqueue(status, ids, t, interrupt), plan_id
        goal_id = len(status.goals) + 1
        status = status.with_goal(GoalRecord(goal_id, _KINDS[type(command)], command,
                                             submitted=t))
        status = self._event(status, t, f"goal {goal_id} ({_KINDS[type(command)]}) submitted")
        return self._enqueue(status, (goal_id,), t, interrupt), goal_id

    def _resume(self, status, plan_id, t, interrupt):
        if not isinstance(plan_id, int) or not 1 <= plan_id <= len(status.plans):
            raise ValueError(f"plan_id = {plan_id!r}; allowed: 1..{len(status.plans)}")
        plan = status.plan(plan_id)
        if plan.state not in ("interrupted", "failed"):
            raise ValueError(f"plan {plan_id} is {plan.state!r}; only an interrupted or failed "
                             "plan can be resumed")
        k = plan.interrupted_step
        goal_id = len(status.goals) + 1
        step = plan.plan.steps[k]
        status = status.with_goal(GoalRecord(goal_id, _KINDS[type(step)], step, submitted=t,
                                             plan_id=plan_id, step=k))
        ids = (*plan.goal_ids[:k], goal_id, *plan.goal_ids[k + 1:])
        status = status.with_plan(dataclasses.replace(plan, goal_ids=ids, state="active",
                                                      resumed=plan.resumed + 1))
        status = self._event(status, t, f"plan {plan_id} resumed at step {k} (goal {goal_id})")
        return self._enqueue(status, ids[k:], t, interrupt), goal_id

    def _enqueue(self, status, ids, t, interrupt):
        if interrupt:
            if status.active is not None:
                status = self._stop_goal(status, t, "interrupted",
                                         f"superseded by goal {ids[0]}")
            status = self._drop_queue(status)
        status = dataclasses.replace(status, queue=(*status.queue, *ids), halted=False)
        return self._dispatch(status, t)

    def _drop_queue(self, status):
        """Queued goals stay pending; a plan that had goals queued is interrupted there."""
        for goal_id in status.queue:
            record = status.goal(goal_id)
            if record.plan_id is not None:
                plan = status.plan(record.plan_id)
                if plan.state in ("active", "pending"):
                    status = status.with_plan(dataclasses.replace(
                        plan, state="interrupted", interrupted_step=record.step))
        return dataclasses.replace(status, queue=())

    def _stop_goal(self, status, t, state, message, residuals=(math.nan, math.nan)):
        """Ends the active goal as interrupted/failed; its plan remembers the step."""
        record = dataclasses.replace(status.goal(status.active), state=state, finished=t,
                                     message=message, position_residual=residuals[0],
                                     rotation_residual=residuals[1])
        status = status.with_goal(record)
        if record.plan_id is not None:
            plan = status.plan(record.plan_id)
            status = status.with_plan(dataclasses.replace(
                plan, state="failed" if state == "failed" else "interrupted",
                interrupted_step=record.step))
        status = self._event(status, t, f"goal {record.goal_id} {state}: {message}",
                             logging.WARNING)
        return self._drop_queue(dataclasses.replace(status, active=None))

    def _dispatch(self, status, t):
        if status.active is not None or status.halted or not status.queue:
            return status
        goal_id, queue = status.queue[0], status.queue[1:]
        record = status.goal(goal_id)
        status = status.with_goal(dataclasses.replace(record, state="active"))
        if record.plan_id is not None:
            plan = status.plan(record.plan_id)
            status = status.with_plan(dataclasses.replace(plan, state="active"))
        request = ManagerRequest(status.request.request_id + 1, "goal", record.goal)
        return dataclasses.replace(status, queue=queue, active=goal_id, request=request,
                                   release_request=None)

    # ---- the 50 Hz update ------------------------------------------------------------------
    def _update(self, context, state):
        t = context.get_time()
        status = self.status(context)
        if self._command_port.HasValue(context):
            status = self._take_commands(status, self._command_port.Eval(context), t)
        progress = self._progress_port.Eval(context)
        status = self._follow(status, progress, t)
        running = (status.active is not None and progress.request_id ==
                   status.request.request_id and progress.state == "running")
        if self._joint_fault_port.HasValue(context):
            measured = (self._position_measured_port.Eval(context)
                        if self._position_measured_port.HasValue(context) else None)
            status, stopped = self._fault_stop.check(
                status, t, self._joint_fault_port.Eval(context), measured,
                self._position_command_port.Eval(context)[self._index], running)
            running = running and not stopped
        if running and self._position_measured_port.HasValue(context):
            status = self._check_deviation(context, status, t)
        elif status.release_request is not None and \
                self._position_measured_port.HasValue(context) and \
                self._release.tracking(status, t):
            status = self._release.track(status, self._position_measured_port.Eval(context))
        state.get_mutable_abstract_state(self._status).set_value(self._dispatch(status, t))

    def _take_commands(self, status, commands, t):
        for command in commands:
            if not isinstance(command, MonitorCommand) or command.command_id <= \
                    status.last_command_id:
                continue
            status = dataclasses.replace(status, last_command_id=command.command_id)
            try:
                if isinstance(command.content, Resume):
                    status, _ = self._resume(status, command.content.plan_id, t,
                                             command.interrupt)
                else:
                    validate(command.content, self._spec)
                    status, _ = self._submit(status, command.content, t, command.interrupt)
            except ValueError as error:
                status = self._event(status, t, f"command {command.command_id} refused: "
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
            status = self._stop_goal(status, t, "failed", progress.message,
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

    def _gains(self, context):
        k = (self._stiffness_port.Eval(context) if self._stiffness_port.HasValue(context)
             else self._k_default)
        tau = (self._torque_limit_port.Eval(context)
               if self._torque_limit_port.HasValue(context) else self._tau_default)
        return k, tau

    def _check_deviation(self, context, status, t):
        measured = self._position_measured_port.Eval(context)
        command = self._position_command_port.Eval(context)[self._index]
        residual = (self._residual_port.Eval(context) * self._residual_watched
                    if self._params.residual_ratio > 0 and self._residual_port.HasValue(context)
                    else None)
        deviation = self._release.measure(measured, command, *self._gains(context), residual)
        status = dataclasses.replace(status, deviation_ratio=deviation.ratio)
        if not deviation.over.size:
            return status
        status = self._stop_goal(status, t, "interrupted",
                                 f"deviation: {self._release.detail(deviation)}")
        status, text = self._release.start(status, deviation, t)
        return self._event(status, t, text, logging.WARNING)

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


def _watched(monitored, limbs) -> np.ndarray:
    """1.0 for the monitored joints of `limbs` (all when empty), else 0.0. A limb the robot
    variant lacks watches nothing: one station YAML serves several variants."""
    if not limbs:
        return np.ones(len(monitored))
    return np.array([float(any(n.startswith(limb + "/") for limb in limbs))
                     for n in monitored])


def _node(frame: str, pose: RigidTransform, axes=AXES) -> IkNode:
    if not pose.rotation().IsValid():
        raise ValueError(f"Cartesian goal for frame {frame!r}: rotation\n"
                         f"{pose.rotation().matrix()}\nis not a rotation matrix (orthonormal, "
                         "determinant +1)")
    return IkNode(frame, pose, tuple(axes))
