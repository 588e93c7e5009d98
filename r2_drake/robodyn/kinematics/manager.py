"""TrajectoryManager: position, velocity and acceleration commands for every joint, at 50 Hz.

.. pydrake_system::

    name: TrajectoryManager
    input_ports:
    - trajectory_request (optional)
    output_ports:
    - position_command
    - velocity_command
    - acceleration_command
    - desired_state
    - trajectory_progress

Paper III-A. Every `period` (one unrestricted update), the manager reads `trajectory_request`
(a `ManagerRequest`, from the TrajectoryMonitor); a request with a new id is planned once,
from the current commands (q, v, a of the running motion at this tick, never the measured
state), and then one breadcrumb per tick is sampled from it:

- joint goal: the synchronised trapezoid (or Ruckig) of `plan_joint_trajectory` over all
  joints (named joints to their targets, others to rest);
- breadcrumbs: passed through (`from_breadcrumbs`) from the current commands;
- Cartesian goal: the goal is first checked by IK (unreachable: `failed` with the residual,
  and nothing moves); moving joints stop smoothly first; then each node's pose follows seven
  synchronised trapezoids (quaternion normalised per sample) and every breadcrumb is solved
  by the multi-node IK from the previous commanded q; v = J^+ V and a = J^+ (A - Jdot v);
- release (deviation replan): the offending joints go rapidly from their command to the
  measured position (the part of their command velocity/acceleration pointing further into
  the deviation is dropped: the joint is blocked), the others decelerate smoothly to rest;
- release_update: the released joints re-planned rapidly, from their current commands, to a
  newer measured position (the monitor's tracking of the release); the others' stops go on.

Outputs hold the commands of the last tick (order and size: `joint_names()`, the rigid
model's joints, the order InverseDynamics' `desired_state` uses): `position_command` (rad),
`velocity_command` (rad/s), `acceleration_command` (rad/s^2), `desired_state` = [q; v], and
`trajectory_progress` (a `ManagerProgress`: request id, idle/running/done/failed, times).
A request the planners refuse is reported `failed` with the reason; the commands go on.
"""

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from r2_drake.errors import ConfigError, within
from r2_drake.robodyn.kinematics.generators import GENERATORS
from r2_drake.robodyn.kinematics.goals import CommandSpec, ManagerProgress, ManagerRequest
from r2_drake.robodyn.kinematics.inverse_kinematics import IkParams, InverseKinematics
from r2_drake.robodyn.kinematics.motion import Limits, Motion, MotionPlanner
from r2_drake.robodyn.validation import per_joint, require_finite, require_positive


@dataclasses.dataclass
class TrajectoryManagerParams:
    period: float = 0.02  # s, RoboDyn's update period (50 Hz)
    generator: str = "trapezoid"  # "trapezoid" (the paper's) or "ruckig"
    # Per joint (one entry shared by all joints, or one per joint of `joint_names()`):
    v_max: list[float] = dataclasses.field(default_factory=lambda: [0.5])  # rad/s
    a_max: list[float] = dataclasses.field(default_factory=lambda: [1.0])  # rad/s^2
    release_v_max: list[float] = dataclasses.field(default_factory=lambda: [2.0])  # rad/s
    release_a_max: list[float] = dataclasses.field(default_factory=lambda: [8.0])  # rad/s^2
    v_max_linear: float = 0.1  # m/s, Cartesian position rate per axis
    a_max_linear: float = 0.2  # m/s^2
    v_max_quaternion: float = 0.25  # 1/s per quaternion component (about 0.5 rad/s)
    a_max_quaternion: float = 0.5  # 1/s^2
    ik: IkParams = dataclasses.field(default_factory=IkParams)
    # rad; []: the model's default angles (0, or the nearest limit where 0 is outside)
    initial_positions: list[float] = dataclasses.field(default_factory=list)

    def check(self) -> None:
        """ConfigError naming the field; the per-joint lists' lengths are checked against the
        model's joints when the manager is built."""
        require_positive("period", self.period)
        if self.generator not in GENERATORS:
            raise ConfigError(f"generator = {self.generator!r}; allowed: {sorted(GENERATORS)}")
        for field in ("v_max", "a_max", "release_v_max", "release_a_max", "v_max_linear",
                      "a_max_linear", "v_max_quaternion", "a_max_quaternion"):
            require_positive(field, getattr(self, field))
        require_finite("initial_positions", self.initial_positions)
        within("ik", self.ik.check)


class TrajectoryManager(LeafSystem):
    """RoboDyn's Trajectory Manager over `models` (a `RigidModels`: one rigid plant per base,
    the same joints): the bases give the frames Cartesian goals may be expressed in."""

    def __init__(self, models, params: TrajectoryManagerParams | None = None):
        super().__init__()
        self._params = params = params or TrajectoryManagerParams()
        params.check()
        names = tuple(models.joint_names())
        n = len(names)
        rates = {}
        for field in ("v_max", "a_max", "release_v_max", "release_a_max"):
            rates[field] = require_positive(field, per_joint(field, getattr(params, field), n))
        try:  # the planning limits' joint names are checked on the model
            self._iks = [InverseKinematics(models.rooted(i).plant, names, params.ik)
                         for i in range(len(models.bases()))]
        except ConfigError as error:
            raise ConfigError(f"trajectory_manager.ik.{error}") from error
        lower, upper = self._iks[0].position_limits()
        self._spec = CommandSpec(
            names, lower, upper,
            {base: frozenset(ik.frame_names()) for base, ik in zip(models.bases(), self._iks,
                                                                 strict=True)},
        )
        limits = Limits(
            **rates,
            linear=(params.v_max_linear, params.a_max_linear),
            quaternion=(params.v_max_quaternion, params.a_max_quaternion),
        )
        self._planner = MotionPlanner(self._spec, limits, self._iks, params.generator)
        q0 = self._default_positions(models, names) if not params.initial_positions else (
            np.asarray(params.initial_positions, dtype=float))
        self._check_positions("initial_positions", q0)
        self._motion = self.DeclareAbstractState(
            AbstractValue.Make(Motion(q0, np.zeros(n), np.zeros(n))))

        self._request_port = self.DeclareAbstractInputPort(
            "trajectory_request", AbstractValue.Make(ManagerRequest(0, "none")))
        self.DeclarePeriodicUnrestrictedUpdateEvent(params.period, 0.0, self._update)
        state = {self.abstract_state_ticket(self._motion)}

        def vector_port(name, size, getter):
            return self.DeclareVectorOutputPort(
                name, size, lambda c, o: o.SetFromVector(getter(self._get_motion(c))), state)

        self._position_port = vector_port("position_command", n, lambda m: m.q)
        self._velocity_port = vector_port("velocity_command", n, lambda m: m.v)
        self._acceleration_port = vector_port("acceleration_command", n, lambda m: m.a)
        self._desired_state_port = vector_port(
            "desired_state", 2 * n, lambda m: np.concatenate([m.q, m.v]))
        self._progress_port = self.DeclareAbstractOutputPort(
            "trajectory_progress", lambda: AbstractValue.Make(ManagerProgress(0, "idle")),
            lambda c, o: o.set_value(self._get_motion(c).progress), state)

    def _check_positions(self, field, q):
        n = len(self._spec.joint_names)
        if q.shape != (n,) or not np.all(np.isfinite(q)):
            raise ValueError(f"{field} = {q.tolist()}; need {n} finite entries "
                             f"(order: joint_names())")
        bad = np.flatnonzero((q < self._spec.lower) | (q > self._spec.upper))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"{field}[{i}] = {q[i]!r} for joint {self._spec.joint_names[i]!r} "
                             f"is outside [{self._spec.lower[i]}, {self._spec.upper[i]}] rad")

    def _get_motion(self, context) -> Motion:
        return context.get_abstract_state(self._motion).get_value()

    def _update(self, context, state):
        t = context.get_time()
        motion = self._planner.tick(self._get_motion(context), t)  # the commands at t
        if self._request_port.HasValue(context):
            request = self._request_port.Eval(context)
            if request.kind != "none" and request.request_id > motion.progress.request_id:
                try:  # planned from the commands at t; sampled at 0 it gives them back
                    motion = self._planner.tick(self._planner.start(motion, request, t), t)
                except ValueError as error:  # reported, and the current commands go on
                    motion = dataclasses.replace(motion, progress=ManagerProgress(
                        request.request_id, "failed", t, t, f"refused: {error}"))
        state.get_mutable_abstract_state(self._motion).set_value(motion)

    @staticmethod
    def _default_positions(models, names) -> np.ndarray:
        """The model's default joint angles (within the joint limits)."""
        plant = models.rooted(0).plant
        context = plant.CreateDefaultContext()
        return np.array([plant.GetJointByName(n).get_angle(context) for n in names])

    def set_initial_positions(self, context, q) -> None:
        """Sets the command (rad, `joint_names()` order) at rest, e.g. to the measured posture
        at start-up; the only time the commands are taken from outside."""
        q = np.asarray(q, dtype=float)
        self._check_positions("q", q)
        n = q.size
        context.get_mutable_abstract_state(self._motion).set_value(
            Motion(q.copy(), np.zeros(n), np.zeros(n)))

    def joint_names(self) -> tuple[str, ...]:
        return self._spec.joint_names

    def command_spec(self) -> CommandSpec:
        """Joints, limits, bases and frames, for checking commands (TrajectoryMonitor)."""
        return self._spec

    def inverse_kinematics(self, base: str) -> InverseKinematics:
        """The IK solver on the model rooted at `base`."""
        return self._iks[self._spec.bases.index(base)]

    def get_trajectory_request_input_port(self):
        return self._request_port

    def get_position_command_output_port(self):
        return self._position_port

    def get_velocity_command_output_port(self):
        return self._velocity_port

    def get_acceleration_command_output_port(self):
        return self._acceleration_port

    def get_desired_state_output_port(self):
        return self._desired_state_port

    def get_trajectory_progress_output_port(self):
        return self._progress_port
