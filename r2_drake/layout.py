"""The packed vectors ("bundles") of the drives at 5 kHz: the sensors' signals to the loops
and each loop's whole result to the next (shared by the plant side and the Multi-Loop).

At 5 kHz each Python crossing (a callback, an input `Eval`) costs about 2 us, so every loop
computes its law once, in one output port, and writes one vector: its commands first (what
the next loop reads), then its flags, then what its own update needs. The next loop
reads that port directly and picks its fields by offset; the update reads the same (cached)
port. Each layout below is the contract between the system that writes it and those that
read it; `Layout.pack` builds one (tests, sources), `Layout.get` reads a field.

Fields are n entries (one per joint) unless a size is given. Flags are 1.0 or 0.0.
"""

import dataclasses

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


def _layout(n: int, *fields) -> Layout:
    return Layout(tuple((f, n) if isinstance(f, str) else f for f in fields))


def sensed(n: int, series_elastic: bool) -> Layout:
    """The drivers' linear (and noise-added) sensor signals: motor_velocity [rad/s, motor
    side], position and velocity of the link [rad, rad/s], spring_deflection [rad]."""
    if series_elastic:
        return _layout(n, "motor_velocity", "position", "velocity", "spring_deflection")
    return _layout(n, "motor_velocity", "position", "velocity")


def encoder(n: int) -> Layout:
    """MotorEncoder: motor_position [rad, motor side], electrical_angle [rad], counts."""
    return _layout(n, "motor_position", "electrical_angle", "counts")


def phase_currents(n: int) -> Layout:
    """PhaseCurrentSensor: the two sensed phases [A]."""
    return _layout(n, "phase_current_a", "phase_current_b")


def desired_state(n: int) -> Layout:
    """RoboDyn's 50 Hz breadcrumbs into the outer loops: q_cmd [rad], v_cmd [rad/s]."""
    return _layout(n, "position_command", "velocity_command")


def dynamics(n: int) -> Layout:
    """RoboDyn's impedance parameters and feedforwards into the ImpedanceLoop (50 Hz)."""
    return _layout(n, "stiffness", "damping", "torque_limit", "torque_feedforward",
                   "gravity_torque")


def crumbs_size(n: int) -> int:
    """The breadcrumb state of n joints (`kernels.breadcrumb_reference`)."""
    return 4 * n + 2


def impedance(n: int) -> Layout:
    return _layout(n, "torque_desired", "acceleration_desired", "feedback_torque",
                   "feedback_saturated", "command_stale", "error", "feedback",
                   ("crumbs_next", crumbs_size(n)), ("crumbs_changed", 1))


def position(n: int) -> Layout:
    return _layout(n, "motor_velocity_desired", "motor_acceleration_desired",
                   "command_stale", "error", ("crumbs_next", crumbs_size(n)),
                   ("crumbs_changed", 1))


def torque(n: int) -> Layout:
    return _layout(n, "motor_velocity_desired", "motor_acceleration_desired", "error",
                   "torque_desired")


def velocity_command(n: int, series_elastic: bool) -> Layout:
    """What feeds a VelocityLoop: the TorqueLoop's bundle, or the PositionLoop's."""
    return torque(n) if series_elastic else position(n)


def velocity(n: int) -> Layout:
    return _layout(n, "current_desired", "velocity_limited", "hardstop_active", "error")


# The CurrentLoop's joint_fault codes (`current`), for reports.
FAULT_NAMES = {1: "over-current trip", 2: "non-finite input",
               3: "phase currents implausible: sensorless",
               4: "motor speed against motor encoder",
               5: "motor encoder against link position + spring deflection",
               6: "link speed against link position",
               7: "spring torque against motor current"}
DRIVING_FAULTS = frozenset({3})  # codes with which the drive still drives (bridge closed)


def current(n: int) -> Layout:
    """joint_fault (latched): 0 none, 1 over-current trip, 2 non-finite input, 3 implausible
    phase currents (running sensorless), 4 motor speed against the motor encoder, 5 motor
    encoder against link position plus spring deflection, 6 link speed against link
    position, 7 spring torque against the torque the motor current implies (all but 3: the
    bridge open, `bridge_open` 1.0). measured: the current estimate the law used;
    motor_velocity: the speed it used; d_current: the measured d-axis current; sensor_ticks
    and the residuals, motor_position, link_position, torque_residual [N m], torque_ticks:
    what the sensor checks compare the next tick with (`kernels.current.current_law`)."""
    return _layout(n, "voltage", "voltage_saturated", "error", "predicted", "over_ticks",
                   "joint_fault", "measured", "motor_velocity", "d_current", "sensor_ticks",
                   "motor_residual", "link_residual", "motor_position", "link_position",
                   "bridge_open", "torque_residual", "torque_ticks")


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
