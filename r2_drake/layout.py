"""The packed vectors ("bundles") of the drives at 5 kHz: the sensors' signals to the loops
and each loop's whole result to the next (shared by the plant side and the Multi-Loop).

At 5 kHz each Python crossing (a callback, an input `Eval`) costs about 2 us, so every loop
computes its law once, in one output port, and writes one vector: its commands first (what
the next loop reads), then its flags, then what its own update needs. The next loop
reads that port directly and picks its fields by offset; the update reads the same (cached)
port. Each layout below is the contract between the system that writes it and those that
read it; `Layout.pack` builds one (tests, sources), `Layout.get` reads a field.

Fields are n entries (one per joint) unless a size is given. Flags are 1.0 or 0.0.

The compiled kernels (`r2_drake/multiloop/kernels/`, `r2_drake/plant/kernels.py`) index the
same vectors, their parameter tables and their states through the field sets below
(`fields`): a namedtuple of row or field numbers, which numba reads as compile-time
constants, so a kernel writes `p[CURRENT_PARAMS.kp, i]` or `out[CURRENT.error * n + i]`
and its loop builds `p` by name (`table`). Each order is written once, here.
"""

import collections
import dataclasses
import zlib

import numpy as np


@dataclasses.dataclass(frozen=True)
class Layout:
    """Named fields packed in order in one vector."""

    fields: tuple[tuple[str, int], ...]

    @property
    def size(self) -> int:
        return sum(size for _, size in self.fields)

    def slice(self, name: str) -> slice:
        start = 0
        for field, size in self.fields:
            if field == name:
                return slice(start, start + size)
            start += size
        raise KeyError(f"field {name!r} not in {[f for f, _ in self.fields]}")

    def get(self, vector, name: str) -> np.ndarray:
        return np.asarray(vector)[self.slice(name)]

    def selector(self, name: str) -> np.ndarray:
        """S with S @ vector = the field (for a C++ `MatrixGain` that reads one field)."""
        field = self.slice(name)
        return np.eye(self.size)[field]

    def pack(self, **values) -> np.ndarray:
        """The vector with the named fields set (a scalar fills its field); others are 0."""
        unknown = set(values) - {f for f, _ in self.fields}
        if unknown:
            raise KeyError(f"fields {sorted(unknown)} not in {[f for f, _ in self.fields]}")
        vector = np.zeros(self.size)
        for name, value in values.items():
            vector[self.slice(name)] = value
        return vector


def fields(*names: str):
    """The field set `names`: a namedtuple whose field `name` is its position (a kernel
    parameter table's row, or a vector's field: n entries from `position * n`)."""
    return collections.namedtuple("Fields", names)(*range(len(names)))


def table(rows, **values) -> np.ndarray:
    """The parameter table p[row, joint] of a kernel: one row per field of `rows` (a
    `fields` set), each given by its name, so no row can be left out or put in the wrong
    place."""
    if set(values) != set(rows._fields):
        raise KeyError(f"rows {sorted(set(rows._fields) - set(values))} missing, "
                       f"{sorted(set(values) - set(rows._fields))} unknown")
    return np.array([values[name] for name in rows._fields])


def _layout(n: int, *fields) -> Layout:
    return Layout(tuple((f, n) if isinstance(f, str) else f for f in fields))


def per_joint(field_set, n: int) -> Layout:
    """The vector of `field_set` (a `fields` set), n entries each."""
    return _layout(n, *field_set._fields)


SENSED = fields("motor_velocity", "position", "velocity", "spring_deflection")
ENCODER = fields("motor_position", "electrical_angle", "counts")
PHASE_CURRENTS = fields("phase_current_a", "phase_current_b")
DESIRED_STATE = fields("position_command", "velocity_command")
DYNAMICS = fields("stiffness", "damping", "torque_limit", "torque_feedforward",
                  "gravity_torque")


def sensed(n: int, series_elastic: bool) -> Layout:
    """The drivers' linear (and noise-added) sensor signals: motor_velocity [rad/s, motor
    side], position and velocity of the link [rad, rad/s], spring_deflection [rad] (series
    elastic only: a rigid joint's vector ends before it)."""
    names = SENSED._fields
    return _layout(n, *(names if series_elastic else names[:SENSED.spring_deflection]))


def encoder(n: int) -> Layout:
    """MotorEncoder: motor_position [rad, motor side], electrical_angle [rad], counts."""
    return _layout(n, *ENCODER._fields)


def phase_currents(n: int) -> Layout:
    """PhaseCurrentSensor: the two sensed phases [A]."""
    return _layout(n, *PHASE_CURRENTS._fields)


def desired_state(n: int) -> Layout:
    """RoboDyn's 50 Hz breadcrumbs into the outer loops: q_cmd [rad], v_cmd [rad/s]."""
    return _layout(n, *DESIRED_STATE._fields)


def dynamics(n: int) -> Layout:
    """RoboDyn's impedance parameters and feedforwards into the ImpedanceLoop (50 Hz)."""
    return _layout(n, *DYNAMICS._fields)


# The breadcrumb state (`kernels.breadcrumb`): the last crumb's q_cmd, v_cmd and
# acceleration (n each, CRUMBS), its time and the primed flag (one each, CRUMB_CLOCK, from
# len(CRUMBS) * n), then each joint's own crumb time (n, after the clock).
CRUMBS = fields("position_command", "velocity_command", "acceleration")
CRUMB_CLOCK = fields("time", "primed")
# The breadcrumb reference the outer loops read (n each), then the next breadcrumb state
# and 1.0 if it changed (`reference`).
REFERENCE = fields("position_reference", "velocity_reference", "acceleration_reference",
                   "stale")


CRUMBS_PER_JOINT = len(CRUMBS) + 1  # and each joint's own crumb time
CRUMBS_SHARED = len(CRUMB_CLOCK)


def crumbs_size(n: int) -> int:
    """The breadcrumb state of n joints (`kernels.breadcrumb_reference`)."""
    return CRUMBS_PER_JOINT * n + CRUMBS_SHARED


def reference(n: int) -> Layout:
    """`kernels.breadcrumb.breadcrumb_reference`'s result, the outer loops' scratch."""
    return _layout(n, *REFERENCE._fields, ("crumbs_next", crumbs_size(n)),
                   ("crumbs_changed", 1))


IMPEDANCE = fields("torque_desired", "acceleration_desired", "feedback_torque",
                   "feedback_saturated", "command_stale", "error", "feedback", "crumbs_next")
# The head of both bundles that feed a VelocityLoop (`velocity_command`).
VELOCITY_COMMAND = fields("motor_velocity_desired", "motor_acceleration_desired")
POSITION = fields(*VELOCITY_COMMAND._fields, "command_stale", "error", "crumbs_next")
TORQUE = fields(*VELOCITY_COMMAND._fields, "error", "torque_desired")
VELOCITY = fields("current_desired", "velocity_limited", "hardstop_active", "error")


def impedance(n: int) -> Layout:
    """IMPEDANCE (n each), of which crumbs_next is the next breadcrumb state, then
    crumbs_changed (1)."""
    *per_joint, crumbs = IMPEDANCE._fields
    return _layout(n, *per_joint, (crumbs, crumbs_size(n)), ("crumbs_changed", 1))


def position(n: int) -> Layout:
    """POSITION (n each), of which crumbs_next is the next breadcrumb state, then
    crumbs_changed (1)."""
    *per_joint, crumbs = POSITION._fields
    return _layout(n, *per_joint, (crumbs, crumbs_size(n)), ("crumbs_changed", 1))


def torque(n: int) -> Layout:
    return _layout(n, *TORQUE._fields)


def velocity_command(n: int, series_elastic: bool) -> Layout:
    """What feeds a VelocityLoop: the TorqueLoop's bundle, or the PositionLoop's."""
    return torque(n) if series_elastic else position(n)


def velocity(n: int) -> Layout:
    return _layout(n, *VELOCITY._fields)


# The CurrentLoop's joint_fault codes (`current`), for reports.
FAULT_NAMES = {1: "over-current trip", 2: "non-finite input",
               3: "phase currents implausible: sensorless",
               4: "motor speed against motor encoder",
               5: "motor encoder against link position + spring deflection",
               6: "link speed against link position",
               7: "spring torque against motor current"}
DRIVING_FAULTS = frozenset({3})  # codes with which the drive still drives (bridge closed)

CURRENT = fields("voltage", "voltage_saturated", "error", "predicted", "over_ticks",
                 "joint_fault", "measured", "motor_velocity", "d_current", "sensor_ticks",
                 "motor_residual", "link_residual", "motor_position", "link_position",
                 "bridge_open", "torque_residual", "torque_ticks")


def current(n: int) -> Layout:
    """joint_fault (latched): 0 none, 1 over-current trip, 2 non-finite input, 3 implausible
    phase currents (running sensorless), 4 motor speed against the motor encoder, 5 motor
    encoder against link position plus spring deflection, 6 link speed against link
    position, 7 spring torque against the torque the motor current implies (all but 3: the
    bridge open, `bridge_open` 1.0). measured: the current estimate the law used;
    motor_velocity: the speed it used; d_current: the measured d-axis current; sensor_ticks
    and the residuals, motor_position, link_position, torque_residual [N m], torque_ticks:
    what the sensor checks compare the next tick with (`kernels.current.current_law`)."""
    return _layout(n, *CURRENT._fields)


# The kernels' parameter tables (rows; what each holds: the kernel's docstring) and states
# (fields of n, each after the part named with it).
CURRENT_PARAMS = fields(
    "current_limit", "kp", "ki", "sensed", "decay", "gain", "feedforward_gain", "back_emf",
    "back_emf_feedforward", "bus_voltage", "trip_current", "trip_ticks",
    "plausibility_tolerance", "plausibility_ticks", "sensor_check", "gear_ratio",
    "speed_tolerance", "position_tolerance", "leak", "sensor_ticks", "period",
    "observer_gain", "spring_stiffness", "motor_torque", "coulomb", "inverse_smoothing",
    "viscous", "inertia_rate", "torque_decay", "torque_tolerance", "torque_ticks")
# After the integral (n, where any joint is sensed) and the prediction (n, where any is
# sensorless).
CURRENT_STATE = fields(
    "over_ticks", "fault", "estimate", "speed", "implausible_ticks", "sensor_ticks",
    "motor_residual", "link_residual", "motor_position", "link_position", "primed",
    "torque_residual", "torque_ticks", "command")

VELOCITY_PARAMS = fields("speed_limit", "gear_ratio", "twice_deceleration", "upper", "lower",
                         "kp", "ki", "coulomb", "viscous", "inertia",
                         "inverse_torque_constant")
VELOCITY_STATE = fields("integral")
TORQUE_PARAMS = fields("stiffness", "rate_feedforward", "rate_gain", "kp", "ki",
                       "gear_ratio", "acceleration_feedforward")
TORQUE_STATE = fields("integral", "previous_command")
POSITION_PARAMS = fields("max_extrapolation", "kp", "ki", "velocity_feedforward",
                         "gear_ratio", "acceleration_feedforward")
POSITION_STATE = fields("integral")  # after the breadcrumbs
IMPEDANCE_PARAMS = fields("max_extrapolation", "ki", "smoothing")
IMPEDANCE_STATE = fields("integral", "previous_torque")  # after the breadcrumbs; then the
# last finite dynamics packet (DYNAMICS)
ENCODER_PARAMS = fields("gear_ratio", "counts_per_rad", "rad_per_count",
                        "electrical_per_count")

KERNEL_FIELDS = (SENSED, ENCODER, PHASE_CURRENTS, DESIRED_STATE, DYNAMICS, CRUMBS, CRUMB_CLOCK,
                 REFERENCE, IMPEDANCE, VELOCITY_COMMAND, POSITION, TORQUE, VELOCITY, CURRENT,
                 CURRENT_PARAMS, CURRENT_STATE, VELOCITY_PARAMS, VELOCITY_STATE, TORQUE_PARAMS,
                 TORQUE_STATE, POSITION_PARAMS, POSITION_STATE, IMPEDANCE_PARAMS,
                 IMPEDANCE_STATE, ENCODER_PARAMS)
FINGERPRINT = zlib.crc32(repr([f._fields for f in KERNEL_FIELDS]).encode())
"""Changes with any field set above: what `recompile_if_stale` compares."""


def recompile_if_stale(namespace: dict, compiled_fingerprint) -> None:
    """Recompiles the kernels of the module `namespace` (its `globals()`) if they were
    compiled against other field sets than these: numba freezes a kernel's globals (these
    field numbers) into its on-disk cache, and that cache checks only the kernel's own file,
    so an edit here would otherwise leave a kernel reading the old rows. The module's
    `compiled_fingerprint()` is a kernel returning FINGERPRINT: cached, it returns the one
    the module's kernels were compiled with. Run at the kernel module's import."""
    if compiled_fingerprint() == FINGERPRINT:
        return
    compiled_fingerprint.recompile()
    for value in list(namespace.values()):
        function = getattr(value, "py_func", None)
        if function is not None and function.__module__ == namespace["__name__"]:
            value.recompile()  # drops the cached code: compiled afresh at the next call



def declare_field_outputs(system, bundle_port, layout: Layout, names, prerequisites):
    """Output ports `names` of `system`, each one field of `bundle_port`'s vector: readable
    signals for users and logs, not on the 5 kHz path (each is one more crossing)."""
    ports = {}
    for name in names:
        field = layout.slice(name)
        ports[name] = system.DeclareVectorOutputPort(
            name, field.stop - field.start,
            lambda c, out, field=field: out.SetFromVector(bundle_port.Eval(c)[field]),
            prerequisites)
    return ports


def selection_matrix(rows: list[str], columns: list[str]) -> np.ndarray:
    """S with S[i, j] = 1 where rows[i] == columns[j]: picks `rows` out of a `columns` vector."""
    index = {name: j for j, name in enumerate(columns)}
    missing = [name for name in rows if name not in index]
    if missing:
        raise ValueError(f"joints {missing} are not in {columns}")
    S = np.zeros((len(rows), len(columns)))
    S[np.arange(len(rows)), [index[name] for name in rows]] = 1.0
    return S


def finite_vector(value, n: int, what: str, unit: str) -> np.ndarray:
    """`value` as n finite floats (e.g. a system's initial state); ValueError naming `what`."""
    value = np.asarray(value, dtype=float)
    if value.shape != (n,) or not np.all(np.isfinite(value)):
        raise ValueError(f"{what} = {value}; need {n} finite values ({unit})")
    return value
