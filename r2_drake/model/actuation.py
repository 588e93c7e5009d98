"""Actuator figures per joint group, and which source joint belongs to which group.

The public R2 description has no motor, gear or spring figures, so every number here is an
assumption documented in `models/README.md`. The groups follow the paper: every leg joint,
the waist and arm joint0..joint4 are series-elastic; neck, wrists, fingers and grippers are not.
"""

import dataclasses
import math
import re

from r2_drake.errors import ConfigError
from r2_drake.paths import MODELS_DIR
from r2_drake.yaml_config import load_typed


@dataclasses.dataclass
class ActuatorGroup:
    """One joint group's drive train. Motor-side figures are before the gearbox."""

    series_elastic: bool = False
    gear_ratio: float = 100.0  # motor rad per joint rad (dimensionless)
    rotor_inertia: float = 1e-5  # kg m^2, motor side (reflected: rotor_inertia * gear_ratio^2)
    torque_constant: float = 0.05  # N m/A, motor side
    back_emf_constant: float = 0.05  # V s/rad, motor side (equal to k_t in SI)
    resistance: float = 1.0  # ohm, phase-to-phase equivalent in the q-axis model
    inductance: float = 5e-4  # H, q-axis
    pole_pairs: int = 4  # electrical rad per mechanical rad (dimensionless)
    bus_voltage: float = 48.0  # V, bridge saturation
    coulomb_friction: float = 0.0  # N m, motor side
    viscous_friction: float = 0.0  # N m s/rad, motor side
    current_limit: float = 5.0  # A
    torque_limit: float = 10.0  # N m, joint side
    velocity_limit: float = 1.0  # rad/s, joint side
    spring_stiffness: float = 0.0  # N m/rad, series-elastic groups only
    spring_damping: float = 0.0  # N m s/rad, series-elastic groups only
    encoder_counts_per_rev: int = 4096  # motor encoder counts per motor revolution


@dataclasses.dataclass
class ActuationConfig:
    """The groups by name, and which source joints (regular expressions) each one drives."""

    groups: dict[str, ActuatorGroup] = dataclasses.field(default_factory=dict)
    # group name -> regular expressions matched (fully) against source joint names
    members: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    flange_mass: float = 0.001  # kg, the light output flange between motor and spring
    flange_inertia: float = 1e-6  # kg m^2, about each axis
    # source joint name -> its own figures, in place of its group's (an actuation overlay,
    # `r2_drake.model.actuation_overlay`); the joint keeps its group's name (and gains)
    joints: dict[str, ActuatorGroup] = dataclasses.field(default_factory=dict)

    def group_name_of(self, joint_name: str) -> str:
        """The group that drives `joint_name`; ValueError when none or several match."""
        found = [
            group
            for group, patterns in self.members.items()
            if any(re.fullmatch(p, joint_name) for p in patterns)
        ]
        if len(found) != 1:
            raise ConfigError(
                f"joint {joint_name!r} matches {len(found)} actuator groups {found}; "
                f"exactly one of {sorted(self.members)} must match"
            )
        return found[0]

    def group_of(self, joint_name: str) -> ActuatorGroup:
        """The figures that drive `joint_name`: its own where an overlay gave some."""
        if joint_name in self.joints:
            return self.joints[joint_name]
        return self.groups[self.group_name_of(joint_name)]


DEFAULT_ACTUATION_FILE = MODELS_DIR / "r2" / "actuation.yaml"


def load_actuation(filename=DEFAULT_ACTUATION_FILE) -> ActuationConfig:
    """Load and check an actuation config (every member group must be defined)."""
    config = load_typed(ActuationConfig, filename=filename)
    missing = sorted(set(config.members) - set(config.groups))
    if missing:
        raise ConfigError(f"{filename}: members name undefined groups {missing}")
    for name, group in config.groups.items():
        check_group(group, f"{filename}: groups.{name}")
    for name, group in config.joints.items():
        check_group(group, f"{filename}: joints.{name}")
    return config


POSITIVE_FIELDS = ("gear_ratio", "rotor_inertia", "torque_constant", "resistance",
                   "inductance", "bus_voltage", "current_limit", "torque_limit",
                   "velocity_limit", "pole_pairs", "encoder_counts_per_rev")


def check_group(group: ActuatorGroup, where: str) -> None:
    """ValueError naming `where` and the field unless every figure is in its range: finite,
    the POSITIVE_FIELDS > 0, the rest >= 0, and a series-elastic spring stiffer than 0."""
    for field in dataclasses.fields(group):
        value = getattr(group, field.name)
        if field.type is bool:
            continue
        if not math.isfinite(value):
            raise ConfigError(f"{where}.{field.name} = {value}; must be finite")
        if field.name in POSITIVE_FIELDS and not value > 0:
            raise ConfigError(f"{where}.{field.name} = {value}; must be > 0")
        if not value >= 0:
            raise ConfigError(f"{where}.{field.name} = {value}; must be >= 0")
    if group.series_elastic and not group.spring_stiffness > 0:
        raise ConfigError(f"{where}.spring_stiffness = {group.spring_stiffness}; a "
                          "series-elastic group needs > 0")
