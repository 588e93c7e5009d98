"""Where each drive's coordinates sit in a MultibodyPlant's state vector (a sensor helper).

A drive is a source joint with an actuator named after it: a series-elastic NAME has its
motor coordinate on `NAME/motor` and its spring on `NAME/spring`; a rigid NAME is one joint.
Indices address the plant's full state x = [q, v] (its `state` output port), so the plant
systems read the plant state with one numpy fancy index per tick.
"""

import dataclasses

import numpy as np
from pydrake.multibody.tree import JointActuatorIndex

from r2_drake.errors import ConfigError
from r2_drake.model.actuation import ActuationConfig

_MOTOR, _SPRING = "/motor", "/spring"


def actuator_names(plant) -> list[str]:
    """Actuator names in actuator-index order (the order of the plant's actuation input)."""
    return [plant.get_joint_actuator(JointActuatorIndex(i)).name()
            for i in range(plant.num_actuators())]


@dataclasses.dataclass(frozen=True)
class DriveIndex:
    names: tuple[str, ...]  # source joint names, in the order of the system's ports
    motor_q: np.ndarray  # index of the joint-side motor coordinate in x
    motor_v: np.ndarray  # index of its velocity in x
    spring_q: np.ndarray  # index of the spring coordinate in x (-1: rigid joint)
    spring_v: np.ndarray  # index of the spring velocity in x (-1: rigid joint)
    groups: tuple  # the ActuatorGroup of each drive

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def series_elastic(self) -> np.ndarray:
        return self.spring_q >= 0

    def column(self, field: str) -> np.ndarray:
        """One ActuatorGroup field per drive, as a float array."""
        return np.array([getattr(g, field) for g in self.groups], dtype=float)

    def link_position(self, x: np.ndarray) -> np.ndarray:
        """Link angle [rad] = motor coordinate + spring deflection (0 for rigid joints)."""
        return x[self.motor_q] + np.where(self.series_elastic, x[self.spring_q], 0.0)

    def link_velocity(self, x: np.ndarray) -> np.ndarray:
        return x[self.motor_v] + np.where(self.series_elastic, x[self.spring_v], 0.0)


def drive_index(plant, names, actuation: ActuationConfig, *, owner: str,
                require_spring: bool = False) -> DriveIndex:
    """DriveIndex of the actuated source joints `names` of a finalized plant.

    ValueError (naming `owner`) for an empty list, a name without an actuator, or, with
    `require_spring`, a joint that has no series spring.
    """
    names = tuple(names)
    allowed = actuator_names(plant)
    if not names:
        raise ConfigError(f"{owner}: joint_names is empty; give some of {allowed}")
    nq = plant.num_positions()
    motor_q, motor_v, spring_q, spring_v = [], [], [], []
    for name in names:
        if name not in allowed:
            raise ConfigError(f"{owner}: joint {name!r} has no actuator in this plant; "
                              f"allowed: {allowed}")
        motor = plant.get_joint_actuator(plant.GetJointActuatorByName(name).index()).joint()
        motor_q.append(motor.position_start())
        motor_v.append(nq + motor.velocity_start())
        if plant.HasJointNamed(name + _SPRING):
            spring = plant.GetJointByName(name + _SPRING)
            spring_q.append(spring.position_start())
            spring_v.append(nq + spring.velocity_start())
        elif require_spring:
            raise ConfigError(f"{owner}: joint {name!r} has no series spring ({name}{_SPRING}); "
                              "only series-elastic joints are allowed here")
        else:
            spring_q.append(-1)
            spring_v.append(-1)
    return DriveIndex(
        names=names, motor_q=np.array(motor_q), motor_v=np.array(motor_v),
        spring_q=np.array(spring_q), spring_v=np.array(spring_v),
        groups=tuple(actuation.group_of(name) for name in names))
