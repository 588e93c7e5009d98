"""DynamicsCommands: what the user or a supervisor asks of RoboDyn's dynamic components.

.. pydrake_system::

    name: DynamicsCommands
    input_ports:
    - command (optional)
    output_ports:
    - desired_natural_frequency
    - desired_damping_ratio
    - desired_torque_limit
    - desired_gravity_scale
    - base
    - desired_contact_wrench

Paper III-B: natural frequency and damping ratio per joint (Desired Dynamics), feedback torque
limits per joint (Torque Limits), a gravity factor per limb (Gravity Scale) and the base frame
(Inverse Dynamics); and the contact wrench Inverse Dynamics feeds forward at its contact frame
(a tool pressing on a surface; zero unless set). The targets change only through the `command`
input, a list of `DynamicsCommand`s, each acted on once (a new `command_id`). The outputs are
the held targets with the input's new commands applied, so a command takes effect the moment
it arrives, as a write between simulator steps would; every `period` an unrestricted update
holds them (discrete state), so a sender may then drop what it sent (`CommandSender` does, in
an unrestricted update at the same instant). A refused command (a bad limb,
value or base: `check` says why) is logged and leaves every target as it was, the robot's
last safe command.
"""

import dataclasses
import logging
from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.robodyn.dynamics.gravity_scale import limb_of_joint
from r2_drake.robodyn.validation import require_in_range, require_positive

_LOG = logging.getLogger(__name__)


@dataclasses.dataclass
class DynamicsTargets:
    """Initial targets, applied to every series-elastic joint of every limb."""

    natural_frequency: float = 20.0  # rad/s
    damping_ratio: float = 1.2  # dimensionless
    torque_limit: float = 20.0  # N m
    gravity_scale: float = 0.0  # 0..1

    def check(self) -> None:
        """ConfigError naming the field."""
        require_positive("natural_frequency", self.natural_frequency)
        require_positive("damping_ratio", self.damping_ratio)
        require_in_range("torque_limit", self.torque_limit, 0.0, np.inf)
        require_in_range("gravity_scale", self.gravity_scale, 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class SetDesiredDynamics:
    """wn (rad/s) and zeta for the joints of `limbs`: Desired Dynamics blends to them."""

    limbs: tuple[str, ...]
    natural_frequency: float
    damping_ratio: float


@dataclasses.dataclass(frozen=True)
class SetTorqueLimits:
    """Feedback torque limit (N m) per limb name, e.g. {"r2/left_leg": 100.0}."""

    limits: Mapping[str, float]


@dataclasses.dataclass(frozen=True)
class SetGravityScale:
    """Gravity compensation factor in [0, 1] per limb name."""

    scales: Mapping[str, float]


@dataclasses.dataclass(frozen=True)
class SetBase:
    """RoboDyn's base frame (one of the rigid models' bases)."""

    base: str


@dataclasses.dataclass(frozen=True)
class SetContactWrench:
    """[torque (N m); force (N)] the robot is to exert at Inverse Dynamics' contact frame,
    expressed in that frame (InverseDynamicsParams.contact_frame); zeros: none."""

    wrench: Sequence[float]


@dataclasses.dataclass(frozen=True)
class DynamicsCommand:
    """An entry of the `command` input: acted on once (new `command_id`)."""

    command_id: int
    content: object  # one of the Set* targets above


_TARGETS = ("natural_frequency", "damping_ratio", "torque_limit", "gravity_scale", "base",
            "contact_wrench", "last_command_id")
_PORTS = {"desired_natural_frequency": "natural_frequency",
          "desired_damping_ratio": "damping_ratio", "desired_torque_limit": "torque_limit",
          "desired_gravity_scale": "gravity_scale", "base": "base",
          "desired_contact_wrench": "contact_wrench"}


class DynamicsCommands(LeafSystem):
    def __init__(self, joint_names: Sequence[str], bases: Sequence[str],
                 initial: DynamicsTargets | None = None, *, initial_base: str,
                 period: float = 0.02):
        super().__init__()
        initial = initial or DynamicsTargets()
        self._joints = tuple(joint_names)
        self._limb_of_joint = np.array([limb_of_joint(n) for n in self._joints])
        self._limbs = tuple(dict.fromkeys(self._limb_of_joint))
        self._bases = tuple(bases)
        n, n_limbs = len(self._joints), len(self._limbs)
        self._check_base(initial_base)
        require_positive("period", period)
        initial.check()
        start = {"natural_frequency": np.full(n, initial.natural_frequency),
                 "damping_ratio": np.full(n, initial.damping_ratio),
                 "torque_limit": np.full(n, initial.torque_limit),
                 "gravity_scale": np.full(n_limbs, initial.gravity_scale),
                 "base": [float(self._bases.index(initial_base))],
                 "contact_wrench": np.zeros(6), "last_command_id": [0.0]}
        self._start = {name: np.asarray(start[name], dtype=float) for name in _TARGETS}
        self._state = {name: self.DeclareDiscreteState(value)
                       for name, value in self._start.items()}
        self._command_port = self.DeclareAbstractInputPort("command", AbstractValue.Make([]))
        self._targets = self.DeclareCacheEntry(
            description="the held targets with the input's new commands applied",
            value_producer=ValueProducer(allocate=AbstractValue.Make(dict(self._start)).Clone,
                                         calc=lambda c, v: v.set_value(self._taken(c))),
            prerequisites_of_calc={self.all_state_ticket(), self._command_port.ticket()})
        self._ports = {port: self._declare_output(port, name) for port, name in _PORTS.items()}
        # Unrestricted: at the same instant as a `CommandSender` empties what it sent.
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)

    def _declare_output(self, port: str, name: str):
        return self.DeclareVectorOutputPort(
            port, self._start[name].size,
            lambda c, o: o.SetFromVector(self._targets.Eval(c)[name]),
            {self._targets.ticket()})

    def limbs(self) -> tuple[str, ...]:
        return self._limbs

    def joint_names(self) -> tuple[str, ...]:
        return self._joints

    def bases(self) -> tuple[str, ...]:
        return self._bases

    def get_output_port_named(self, name: str):
        return self._ports[name]

    def get_command_input_port(self):
        return self._command_port

    # --- reading ------------------------------------------------------------------------
    def contact_wrench(self, context) -> np.ndarray:
        return self._targets.Eval(context)["contact_wrench"].copy()

    def _value(self, context, name: str) -> np.ndarray:
        return context.get_discrete_state(self._state[name]).get_value()

    # --- commands -----------------------------------------------------------------------
    def check(self, content) -> None:
        """ValueError naming the field, the value and what is allowed, if `content` (a Set*
        target) would be refused."""
        self._apply({name: value.copy() for name, value in self._start.items()}, content)

    def _update(self, context, state):
        for name, value in self._taken(context, log=True).items():
            state.get_mutable_discrete_state(self._state[name]).set_value(value)

    def _taken(self, context, log: bool = False) -> dict:
        """The held targets with the input's new commands applied in order (a refused one
        skipped, and logged if `log`)."""
        values = {name: self._value(context, name).copy() for name in _TARGETS}
        if not self._command_port.HasValue(context):
            return values
        for command in self._command_port.Eval(context):
            if not isinstance(command, DynamicsCommand) or \
                    command.command_id <= values["last_command_id"][0]:
                continue
            try:
                values = self._apply({k: v.copy() for k, v in values.items()}, command.content)
            except ValueError as error:
                if log:
                    _LOG.error("t = %.3f s: dynamics command %d refused: %s",
                               context.get_time(), command.command_id, error)
            values["last_command_id"][0] = command.command_id
        return values

    def _apply(self, values: dict, content) -> dict:
        """`values` (name -> array) with `content` applied; ValueError if it is refused."""
        if isinstance(content, SetDesiredDynamics):
            mask = self._limb_mask(content.limbs)
            values["natural_frequency"][mask] = require_positive(
                "natural_frequency", content.natural_frequency)
            values["damping_ratio"][mask] = require_positive("damping_ratio",
                                                             content.damping_ratio)
        elif isinstance(content, SetTorqueLimits):
            for limb, value in content.limits.items():
                self._limb_mask([limb])
                value = require_in_range(f"torque_limit[{limb}]", value, 0.0, 1e4)
                values["torque_limit"][self._limb_mask([limb])] = value
        elif isinstance(content, SetGravityScale):
            for limb, value in content.scales.items():
                self._limb_mask([limb])
                values["gravity_scale"][self._limbs.index(limb)] = require_in_range(
                    f"gravity_scale[{limb}]", value, 0.0, 1.0)
        elif isinstance(content, SetBase):
            self._check_base(content.base)
            values["base"][0] = float(self._bases.index(content.base))
        elif isinstance(content, SetContactWrench):
            wrench = np.asarray(content.wrench, dtype=float).reshape(-1)
            if wrench.shape != (6,) or not np.all(np.isfinite(wrench)):
                raise ValueError(f"contact_wrench = {np.asarray(content.wrench).tolist()}; "
                                 "expected 6 finite numbers [torque (N m); force (N)]")
            values["contact_wrench"] = wrench
        else:
            raise ValueError(f"dynamics command content {content!r}; allowed: SetDesiredDynamics,"
                             " SetTorqueLimits, SetGravityScale, SetBase, SetContactWrench")
        return values

    def _check_base(self, base: str) -> None:
        if base not in self._bases:
            raise ValueError(f"base = {base!r}; allowed: {list(self._bases)}")

    def _limb_mask(self, limbs: Sequence[str]) -> np.ndarray:
        unknown = [limb for limb in limbs if limb not in self._limbs]
        if unknown or not limbs:
            raise ValueError(f"limbs = {list(limbs)}; allowed: {list(self._limbs)}")
        return np.isin(self._limb_of_joint, list(limbs))
