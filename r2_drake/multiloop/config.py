"""Typed configs of the Multi-Loop controller: per-loop gains per joint group, and the
controller's belief about each actuator.

Gains, limits and periods are pre-tuned start-up figures (paper II-A: "all loops except the
impedance loop are configured upon start up"); the impedance loop's stiffness, damping,
torque limit and feedforwards arrive on input ports instead. The file
`diagrams/multiloop_gains.yaml` holds one `SeriesElasticGains` per series-elastic group (leg,
waist, arm_shoulder, arm_elbow) and one `RigidJointGains` per other group (neck, wrist,
finger, gripper); load it with `load_multiloop_gains()`.

`ActuatorModel` is what the controller BELIEVES about the motors (numpy arrays, one entry per
joint in the loop's joint order); feedforward terms use it, so it may deliberately differ
from the plant's truth. Build it from the model's actuation groups with `from_groups`.
"""

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from r2_drake.errors import ConfigError
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.yaml_config import load_checked

DEFAULT_GAINS_FILE = DIAGRAMS_DIR / "multiloop_gains.yaml"


@dataclasses.dataclass
class CurrentLoopConfig:
    period: float = 0.0002  # s
    kp: float = 1.0  # V/A
    ki: float = 1000.0  # V/(A s)
    current_feedback: bool = True  # False: sensorless, feedforward only (phases not read)
    electrical_feedforward: bool = True  # R i + L di/dt + k_e omega
    # Over-current trip: measured |i_q| above trip_current_ratio x the current limit for
    # trip_time opens the bridge and latches a joint fault (sensed joints only).
    trip_current_ratio: float = 1.2
    trip_time: float = 0.0008  # s
    # Phase-current plausibility: a measured current vector (i_q, i_d) this far (x the current
    # limit) from the winding model's one-tick prediction (an observer: last estimate,
    # applied voltage) for plausibility_time makes the joint run sensorless (sensed joints).
    plausibility_ratio: float = 0.1
    plausibility_time: float = 0.0006  # s
    observer_time: float = 0.002  # s, how fast the model's estimate follows believed phases
    # Sensor plausibility (5 kHz drives whose phases are read): the motor encoder against the
    # integrated motor speed (speed_tolerance), against link position + spring deflection and
    # the link position against the integrated link speed (position_tolerance); residuals of
    # the integrals leak with check_window; one over its tolerance for sensor_time opens the
    # bridge and latches a joint fault. Off by default so a loop driven by hand need not
    # supply every sensor; diagrams/multiloop_gains.yaml turns it on.
    sensor_check: bool = False
    speed_tolerance: float = 0.02  # rad, motor side
    position_tolerance: float = 5.0e-4  # rad, joint side
    check_window: float = 0.02  # s
    sensor_time: float = 0.0004  # s
    # Torque plausibility (with sensor_check, series-elastic joints): the spring torque k_s x
    # deflection against the torque the measured current implies at the spring (k_t N i minus
    # the modelled friction and rotor inertia), low-passed over torque_filter_time; off by
    # more than torque_tolerance_ratio x the motor's torque at its current limit (k_t N
    # current_limit) for torque_check_time opens the bridge and latches fault 7.
    torque_tolerance_ratio: float = 0.2
    torque_filter_time: float = 0.005  # s
    torque_check_time: float = 0.002  # s


@dataclasses.dataclass
class VelocityLoopConfig:
    period: float = 0.0002  # s
    kp: float = 0.01  # N m s/rad, motor side
    ki: float = 1.0  # N m/rad, motor side
    friction_feedforward: bool = True  # Coulomb + viscous, from ActuatorModel
    inertia_feedforward: bool = True  # rotor_inertia * motor_acceleration_desired
    coulomb_smoothing_velocity: float = 2.0  # rad/s, motor side (tanh width of sign())
    hardstop_deceleration: float = 5.0  # rad/s^2, joint side (braking profile)
    hardstop_margin: float = 0.02  # rad, joint side (stop this far inside the limit)


@dataclasses.dataclass
class TorqueLoopConfig:
    period: float = 0.0002  # s
    kp: float = 80.0  # 1/s (deflection-rate command per deflection error)
    ki: float = 800.0  # 1/s^2
    rate_feedforward: bool = True  # link velocity + d(tau_desired)/dt / k_spring
    acceleration_feedforward: bool = True  # motor acceleration = N * joint acceleration


@dataclasses.dataclass
class ImpedanceLoopConfig:
    period: float = 0.0002  # s
    ki: float = 0.0  # N m/(rad s)
    integrator_enabled: bool = False
    filter_time_constant: float = 0.002  # s, first-order smoothing of the torque command
    # s: a moving joint's breadcrumb older than this means its command link is lost (its
    # reference then brakes to rest at the drive's hardstop_deceleration): one RoboDyn
    # period (20 ms) and a margin
    max_extrapolation: float = 0.025


@dataclasses.dataclass
class PositionLoopConfig:
    period: float = 0.0002  # s
    kp: float = 40.0  # 1/s (joint velocity per joint position error)
    ki: float = 0.0  # 1/s^2
    velocity_feedforward: bool = True  # adds the breadcrumbs' velocity
    max_extrapolation: float = 0.025  # s, as ImpedanceLoopConfig's


# Loop-config fields that must be > 0 (every other number must be >= 0).
POSITIVE_FIELDS = frozenset({
    "period", "trip_current_ratio", "trip_time", "plausibility_ratio", "plausibility_time",
    "coulomb_smoothing_velocity", "hardstop_deceleration", "torque_tolerance_ratio",
    "torque_filter_time", "torque_check_time"})


@dataclasses.dataclass
class SeriesElasticGains:
    """Impedance -> torque -> velocity -> current, all at 5 kHz on the joint's driver."""

    impedance: ImpedanceLoopConfig = dataclasses.field(default_factory=ImpedanceLoopConfig)
    torque: TorqueLoopConfig = dataclasses.field(default_factory=TorqueLoopConfig)
    velocity: VelocityLoopConfig = dataclasses.field(default_factory=VelocityLoopConfig)
    current: CurrentLoopConfig = dataclasses.field(default_factory=CurrentLoopConfig)


@dataclasses.dataclass
class RigidJointGains:
    """Position -> velocity -> current (paper II-C), at the group's own rate."""

    position: PositionLoopConfig = dataclasses.field(default_factory=PositionLoopConfig)
    velocity: VelocityLoopConfig = dataclasses.field(default_factory=VelocityLoopConfig)
    current: CurrentLoopConfig = dataclasses.field(default_factory=CurrentLoopConfig)


@dataclasses.dataclass
class MultiLoopGains:
    leg: SeriesElasticGains = dataclasses.field(default_factory=SeriesElasticGains)
    waist: SeriesElasticGains = dataclasses.field(default_factory=SeriesElasticGains)
    arm_shoulder: SeriesElasticGains = dataclasses.field(default_factory=SeriesElasticGains)
    arm_elbow: SeriesElasticGains = dataclasses.field(default_factory=SeriesElasticGains)
    neck: RigidJointGains = dataclasses.field(default_factory=RigidJointGains)
    wrist: RigidJointGains = dataclasses.field(default_factory=RigidJointGains)
    finger: RigidJointGains = dataclasses.field(default_factory=RigidJointGains)
    gripper: RigidJointGains = dataclasses.field(default_factory=RigidJointGains)

    def check(self) -> None:
        """ValueError naming `group.loop.field` unless every number is finite and >= 0
        (> 0 for periods, time constants of trips and ratios: `POSITIVE_FIELDS`)."""
        for group in dataclasses.fields(self):
            gains = getattr(self, group.name)
            for loop in dataclasses.fields(gains):
                config = getattr(gains, loop.name)
                for field in dataclasses.fields(config):
                    value = getattr(config, field.name)
                    if isinstance(value, bool) or not isinstance(value, int | float):
                        continue
                    where = f"{group.name}.{loop.name}.{field.name} = {value}"
                    if field.name in POSITIVE_FIELDS and not (value > 0 and math.isfinite(value)):
                        raise ConfigError(f"{where}; must be finite and > 0")
                    if not (value >= 0 and math.isfinite(value)):
                        raise ConfigError(f"{where}; must be finite and >= 0")

    def check_command_period(self, period: float, source: str) -> None:
        """ValueError unless every outer loop's max_extrapolation exceeds RoboDyn's `period`
        (s): a moving joint's breadcrumbs would otherwise be taken as lost (and braked) between
        two crumbs. `source` names the gains file."""
        for group in dataclasses.fields(self):
            gains = getattr(self, group.name)
            loop = "impedance" if isinstance(gains, SeriesElasticGains) else "position"
            limit = getattr(gains, loop).max_extrapolation
            if not limit > period:
                raise ConfigError(f"{source}: {group.name}.{loop}.max_extrapolation = {limit} s; "
                                  f"must exceed robodyn_period = {period} s (the breadcrumbs' "
                                  "period; older ones mean a lost command link)")

    def for_groups(self, group_names: Sequence[str]) -> list:
        """One group's gains per joint, e.g. `for_groups(["leg"] * 7 + ["waist"])`."""
        names = [f.name for f in dataclasses.fields(self)]
        for name in group_names:
            if name not in names:
                raise ConfigError(f"joint group {name!r} unknown; allowed: {names}")
        return [getattr(self, name) for name in group_names]


def load_multiloop_gains(filename=DEFAULT_GAINS_FILE) -> MultiLoopGains:
    """The gains file, checked (errors name the file and `group.loop.field`)."""
    return load_checked(MultiLoopGains, filename)


_ACTUATOR_FIELDS = (
    "gear_ratio",  # motor rad per joint rad
    "rotor_inertia",  # kg m^2, motor side
    "torque_constant",  # N m/A
    "back_emf_constant",  # V s/rad, motor side
    "resistance",  # ohm, q-axis
    "inductance",  # H, q-axis
    "bus_voltage",  # V
    "coulomb_friction",  # N m, motor side
    "viscous_friction",  # N m s/rad, motor side
    "current_limit",  # A
    "velocity_limit",  # rad/s, joint side
    "spring_stiffness",  # N m/rad (0 for rigid joints)
)
_POSITIVE_FIELDS = frozenset(_ACTUATOR_FIELDS) - {
    "coulomb_friction", "viscous_friction", "spring_stiffness"
}


@dataclasses.dataclass(frozen=True)
class ActuatorModel:
    """The controller's belief about each joint's drive train (arrays of one entry per joint).

    Field names and units match `r2_drake.model.actuation.ActuatorGroup`; position_lower and
    position_upper [rad, joint side] are the joint limits the virtual hardstop protects.
    """

    gear_ratio: np.ndarray
    rotor_inertia: np.ndarray
    torque_constant: np.ndarray
    back_emf_constant: np.ndarray
    resistance: np.ndarray
    inductance: np.ndarray
    bus_voltage: np.ndarray
    coulomb_friction: np.ndarray
    viscous_friction: np.ndarray
    current_limit: np.ndarray
    velocity_limit: np.ndarray
    spring_stiffness: np.ndarray
    position_lower: np.ndarray
    position_upper: np.ndarray

    def __post_init__(self):
        size = np.size(self.gear_ratio)
        for field in dataclasses.fields(self):
            value = np.array(getattr(self, field.name), dtype=float).reshape(-1)
            value.flags.writeable = False
            if value.shape != (size,):
                raise ConfigError(f"ActuatorModel.{field.name} has {value.size} entries; "
                                  f"gear_ratio has {size}: all fields need one per joint")
            if field.name in _POSITIVE_FIELDS and not np.all(value > 0):
                raise ConfigError(f"ActuatorModel.{field.name} = {value}; must be > 0")
            if not field.name.startswith("position") and not np.all(value >= 0):
                raise ConfigError(f"ActuatorModel.{field.name} = {value}; must be >= 0")
            object.__setattr__(self, field.name, value)
        if not np.all(self.position_lower < self.position_upper):
            raise ConfigError(f"ActuatorModel.position_lower = {self.position_lower} must be "
                              f"< position_upper = {self.position_upper} for every joint")

    @property
    def size(self) -> int:
        return self.gear_ratio.size

    @classmethod
    def from_groups(cls, groups: Sequence, *, position_lower, position_upper):
        """Stack per-joint actuator groups (objects with ActuatorGroup's fields)."""
        columns = {name: [getattr(g, name) for g in groups] for name in _ACTUATOR_FIELDS}
        return cls(**columns, position_lower=position_lower, position_upper=position_upper)


def stack(configs: Sequence, field: str) -> np.ndarray:
    """Column `field` of per-joint configs as a read-only float array."""
    value = np.array([getattr(c, field) for c in configs], dtype=float)
    value.flags.writeable = False
    return value


def common_period(configs: Sequence, owner: str) -> float:
    """The one period shared by all joints of a vectorised loop; ValueError otherwise."""
    if len(configs) == 0:
        raise ConfigError(f"{owner}: configs is empty; give one config per joint")
    periods = {c.period for c in configs}
    if len(periods) != 1 or not next(iter(periods)) > 0:
        raise ConfigError(f"{owner}: period = {sorted(periods)}; all joints of one loop need "
                          "the same period > 0 (build one loop per rate)")
    return periods.pop()


def check_size(actuators: ActuatorModel, configs: Sequence, owner: str) -> int:
    if actuators.size != len(configs):
        raise ConfigError(f"{owner}: {len(configs)} configs but ActuatorModel has "
                          f"{actuators.size} joints; give one config per joint")
    return actuators.size


def nonnegative(configs: Sequence, field: str, owner: str) -> np.ndarray:
    """`stack` that raises ValueError unless every joint's value is >= 0."""
    value = stack(configs, field)
    if not np.all(value >= 0):
        raise ConfigError(f"{owner}: {field} = {value}; must be >= 0 for every joint")
    return value


def stop_deceleration(values: Sequence[float] | None, n: int, owner: str) -> np.ndarray:
    """The joints' deceleration limit [rad/s^2, joint side] for braking a lost command
    link's reference: `values` (one per joint; the drive's `hardstop_deceleration`, its one
    braking figure), None: VelocityLoopConfig's default. ValueError unless n finite and > 0."""
    value = np.full(n, VelocityLoopConfig.hardstop_deceleration) if values is None \
        else np.array(values, dtype=float)
    if value.shape != (n,) or not np.all((value > 0) & np.isfinite(value)):
        raise ConfigError(f"{owner}: deceleration = {value}; allowed: {n} values (one per "
                          "joint), each finite and > 0 [rad/s^2]")
    return value


def positive(configs: Sequence, field: str, owner: str) -> np.ndarray:
    """`stack` that raises ValueError unless every joint's value is finite and > 0."""
    value = stack(configs, field)
    if not np.all((value > 0) & np.isfinite(value)):
        raise ConfigError(f"{owner}: {field} = {value}; must be finite and > 0 for every joint")
    return value
