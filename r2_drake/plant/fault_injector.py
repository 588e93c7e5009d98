"""FaultInjector: sensor faults on one of the drivers' sensor vectors, between the plant's
sensors and the controllers (so the loops see only what a real drive would).

The faults are a parameter of the injector's context (`set_faults`), so a running
simulation can have faults injected and cleared (`World.inject_fault`); which channels
of the vector a fault takes is the injector's `rule` (`drive_channels` for the drives'
vectors)."""

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import AbstractParameterIndex, LeafSystem

from r2_drake.errors import ConfigError
from r2_drake.layout import Layout
from r2_drake.plant.load_cell import LOAD_CELLS

KINDS = ("nan", "zero", "stuck", "dropout", "offset", "gain", "spike", "noise")
# signal -> (vector, field): the vector is "sensed", "encoder", "phase_currents" or
# "desired_state" (RoboDyn's breadcrumbs to the drive: the command link) or "bridge" (the
# bridge voltage the winding gets, "stuck", or the bridge-open flag, "open")
SIGNALS = {
    "motor_velocity": ("sensed", "motor_velocity"),
    "link_position": ("sensed", "position"),
    "link_velocity": ("sensed", "velocity"),
    "spring_deflection": ("sensed", "spring_deflection"),
    "encoder": ("encoder", None),  # motor_position, electrical_angle and counts together
    "phase_current_a": ("phase_currents", "phase_current_a"),
    "phase_current_b": ("phase_currents", "phase_current_b"),
    "command_link": ("desired_state", None),  # RoboDyn's whole packet: `LINK_VECTORS`
    "bridge": ("bridge", None),  # the power stage between the drive and the winding
    # a six-axis load cell (`joint` names the cell, e.g. r2/left_arm/forearm/jr3): all six
    # channels, between the plant and every reader of `load_cell_wrench`
    "load_cell": ("load_cell_wrench", None),
}
# The command link carries both of RoboDyn's 50 Hz vectors to a drive: the breadcrumbs and
# the dynamics (stiffness, damping, torque limit, torque feedforward, gravity torque).
LINK_VECTORS = ("desired_state", "dynamics")
_ENCODER_KINDS = ("nan", "zero", "stuck", "dropout")  # the counts fail as a whole
_LINK_KINDS = ("nan", "dropout")  # a corrupted packet; packets lost (the last one stays)
# open: no current path (as a drive's own open bridge); stuck: at `value` volts whatever the
# drive commands, until the drive opens its bridge power (its trip)
BRIDGE_KINDS = ("open", "stuck")


def kinds_for(signal: str) -> tuple[str, ...]:
    """The fault kinds a signal can take."""
    return {"encoder": _ENCODER_KINDS, "command_link": _LINK_KINDS,
            "bridge": BRIDGE_KINDS}.get(signal, KINDS)


@dataclasses.dataclass
class FaultConfig:
    """One injected fault (an entry of the station YAML's `faults:` list)."""

    signal: str = ""  # a key of SIGNALS
    joint: str = ""  # source joint name, e.g. r2/left_leg/joint3
    kind: str = ""  # `kinds_for(signal)`: stuck, dropout hold the last sample before `start`
    start: float = 0.0  # s
    duration: float = 0.0  # s; 0: until the end of the run
    value: float = 0.0  # offset [signal unit], gain [-], spike [signal unit], noise std,
    # a stuck bridge's voltage [V]

    def check(self, where: str = "fault") -> None:
        if self.signal not in SIGNALS:
            raise ConfigError(f"{where}.signal = {self.signal!r}; allowed: {list(SIGNALS)}")
        kinds = kinds_for(self.signal)
        if self.kind not in kinds:
            raise ConfigError(f"{where}.kind = {self.kind!r}; allowed for {self.signal}: "
                              f"{list(kinds)}")
        if self.signal == "load_cell" and self.joint not in LOAD_CELLS:
            raise ConfigError(f"{where}.joint = {self.joint!r}: a load_cell fault names a load "
                              f"cell; allowed: {sorted(LOAD_CELLS)}")
        for field in ("start", "duration"):
            value = getattr(self, field)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"{where}.{field} = {value}; must be finite and >= 0 (s)")
        if not math.isfinite(self.value):
            raise ConfigError(f"{where}.value = {self.value}; must be finite")

    def active(self, t: float) -> bool:
        return t >= self.start and (self.duration == 0.0 or t < self.start + self.duration)


def drive_channels(key: str, fields: Layout, names, kinds=None):
    """The rule of the injector on the drives' vector `key` ("sensed", "encoder", ...) with
    `fields`, one entry per joint of `names` in each field: a fault (of `kinds`, None: any)
    takes its joint's entry of its signal's field (every field: an encoder, a command link).
    ValueError for a spring signal on a rigid joint."""
    def rule(fault: FaultConfig) -> list[int]:
        vector, field = SIGNALS[fault.signal]
        vectors = LINK_VECTORS if fault.signal == "command_link" else (vector,)
        if key not in vectors or fault.joint not in names or (kinds and fault.kind not in kinds):
            return []
        if field is not None and field not in dict(fields.fields):
            raise ConfigError(f"fault {fault.signal} on {fault.joint}: a rigid joint has no "
                              "spring")
        joint = list(names).index(fault.joint)
        return [fields.slice(name).start + joint
                for name in ([field] if field else [f for f, _ in fields.fields])]
    return rule


class FaultInjector(LeafSystem):
    """Passes a sensor vector through, faulting the channels its faults name.

    .. pydrake_system::

        name: FaultInjector
        input_ports:
        - healthy
        output_ports:
        - faulted

    Both ports have the vector's `size`; `rule(fault)` gives the indices a fault takes
    ([]: not on this vector), `names` the joints (or cells) it carries, for messages. Per
    fault, while active (start <= t < start +
    duration): nan, zero: the channel reads NaN / 0; stuck, dropout: the last sample before
    start (a stuck bridge: `value` volts); open: 1.0 (the bridge-open flag); offset: +
    value; gain: x value; spike: + value at the first tick only; noise: + value x a seeded
    standard normal draw per tick. Only built where a config names faults or asks for
    `fault_injection` (it is one more Python call per vector and evaluation).
    """

    def __init__(self, size: int, rule, names, faults=(), *, period: float, seed: int = 0):
        super().__init__()
        self._rule, self.names = rule, tuple(names)
        self._period, self._seed = period, seed
        self._healthy_port = self.DeclareVectorInputPort("healthy", size)
        # ((index in the vector, fault), ...): the faults now, changed by set_faults
        self._channels_index = self.DeclareAbstractParameter(
            AbstractValue.Make(self._channels(faults)))
        self._held_index = self.DeclareDiscreteState(size)  # the last healthy sample
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._hold)
        self._faulted_port = self.DeclareVectorOutputPort(
            "faulted", size, self._calc_faulted,
            {self.time_ticket(), self.xd_ticket(), self._healthy_port.ticket(),
             self.abstract_parameter_ticket(AbstractParameterIndex(self._channels_index))})

    def _channels(self, faults) -> tuple:
        return tuple((index, fault) for fault in faults for index in self._rule(fault))

    def accepts(self, fault: FaultConfig) -> bool:
        """The fault takes channels of this vector."""
        return bool(self._rule(fault))

    def faults(self, context) -> tuple[FaultConfig, ...]:
        """The faults in `context` (this system's), each once."""
        faults = []
        for _, fault in self._channels_of(context):
            if fault not in faults:
                faults.append(fault)
        return tuple(faults)

    def set_faults(self, context, faults) -> None:
        """Replaces the faults in `context` (this system's) with `faults`."""
        context.get_mutable_abstract_parameter(self._channels_index).set_value(
            self._channels(faults))

    def _channels_of(self, context) -> tuple:
        return context.get_abstract_parameter(self._channels_index).get_value()

    def _hold(self, context, discrete_state):
        """Every entry follows the healthy sample, except those of an active fault (a stuck
        or dropped-out entry keeps the last sample before its start)."""
        healthy = self._healthy_port.Eval(context)
        held = discrete_state.get_mutable_vector(self._held_index).get_mutable_value()
        follow = np.ones(held.size, dtype=bool)
        for index, fault in self._channels_of(context):
            if fault.active(context.get_time()):
                follow[index] = False
        held[follow] = healthy[follow]

    def _calc_faulted(self, context, out):
        t = context.get_time()
        y = np.array(self._healthy_port.Eval(context))
        held = context.get_discrete_state(self._held_index).value()
        tick = round(t / self._period)
        for index, fault in self._channels_of(context):
            if not fault.active(t):
                continue
            kind = fault.kind
            if kind == "nan":
                y[index] = np.nan
            elif kind == "open":  # the bridge-open flag
                y[index] = 1.0
            elif fault.signal == "bridge":  # stuck: the winding gets `value` volts
                y[index] = fault.value
            elif kind == "zero":
                y[index] = 0.0
            elif kind in ("stuck", "dropout"):
                y[index] = held[index]
            elif kind == "offset":
                y[index] += fault.value
            elif kind == "gain":
                y[index] *= fault.value
            elif kind == "spike":
                y[index] += fault.value if t < fault.start + self._period else 0.0
            else:  # noise
                y[index] += fault.value * np.random.default_rng(
                    (self._seed, index, tick)).standard_normal()
        out.SetFromVector(y)

    def get_healthy_input_port(self):
        return self._healthy_port

    def get_faulted_output_port(self):
        return self._faulted_port
