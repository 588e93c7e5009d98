"""Link-side joint angles by source joint name, on either model (series-elastic or rigid)."""

import math

from pydrake.multibody.tree import JointIndex, RevoluteJoint

from r2_drake.errors import ConfigError

_MOTOR, _SPRING = "/motor", "/spring"


def _revolute_joints(plant, instance=None) -> list[RevoluteJoint]:
    joints = [plant.get_joint(JointIndex(i)) for i in range(plant.num_joints())]
    return [
        j for j in joints
        if j.num_positions() == 1 and (instance is None or j.model_instance() == instance)
    ]


def leg_joint_names(side: str) -> list[str]:
    """Source names of the `side` ("left" or "right") leg's 7 joints, base to gripper."""
    return [f"r2/{_side(side)}_leg/joint{i}" for i in range(7)]


def arm_joint_names(side: str) -> list[str]:
    """Source names of the `side` arm's 5 joints and its wrist pitch and yaw, shoulder out."""
    arm = f"r2/{_side(side)}_arm"
    return [f"{arm}/joint{i}" for i in range(5)] + [f"{arm}/wrist/pitch", f"{arm}/wrist/yaw"]


def _side(side: str) -> str:
    if side not in ("left", "right"):
        raise ConfigError(f"side = {side!r}; must be 'left' or 'right'")
    return side


def source_joint_names(plant, instance=None) -> list[str]:
    """Every revolute source joint in the plant, in joint-index order (springs folded in)."""
    names = []
    for joint in _revolute_joints(plant, instance):
        name = joint.name()
        if name.endswith(_SPRING):
            continue
        names.append(name.removesuffix(_MOTOR))
    return names


def series_elastic_joint_names(plant, instance=None) -> list[str]:
    """Source names of the joints that have a motor and a spring, in joint-index order."""
    return [
        j.name().removesuffix(_MOTOR)
        for j in _revolute_joints(plant, instance)
        if j.name().endswith(_MOTOR)
    ]


def set_link_angles(plant, context, angles: dict[str, float], instance=None, *,
                    within_limits: bool = True) -> None:
    """Set link-side angles (rad); a series-elastic joint gets motor = angle, spring = 0.
    An angle outside its joint's limits is refused unless `within_limits` is False (for
    kinematics at the parameter sheet's zero angles, some of which lie outside the limits)."""
    allowed = source_joint_names(plant, instance)
    allowed_set = set(allowed)
    for name, angle in angles.items():
        if name not in allowed_set:
            raise ConfigError(
                f"joint {name!r} is not a joint of this model; allowed: {allowed}"
            )
        if not math.isfinite(angle):
            raise ConfigError(f"angle of joint {name!r} is {angle}; it must be finite")
        limited = _joint(plant, name + _MOTOR, instance) if _has_joint(
            plant, name + _MOTOR, instance) else _joint(plant, name, instance)
        lower, upper = limited.position_lower_limits()[0], limited.position_upper_limits()[0]
        if within_limits and not lower <= angle <= upper:
            raise ConfigError(f"angle of joint {name!r} is {angle} rad; allowed: its limits "
                              f"[{lower:.4g}, {upper:.4g}] rad")
    for name, angle in angles.items():
        if _has_joint(plant, name + _MOTOR, instance):
            _joint(plant, name + _MOTOR, instance).set_angle(context, angle)
            _joint(plant, name + _SPRING, instance).set_angle(context, 0.0)
        else:
            _joint(plant, name, instance).set_angle(context, angle)


def link_angles(plant, context, instance=None) -> dict[str, float]:
    """Link-side angle of every source joint (motor + spring for series-elastic joints)."""
    result = {}
    for name in source_joint_names(plant, instance):
        if _has_joint(plant, name + _MOTOR, instance):
            result[name] = _joint(plant, name + _MOTOR, instance).get_angle(context) + _joint(
                plant, name + _SPRING, instance
            ).get_angle(context)
        else:
            result[name] = _joint(plant, name, instance).get_angle(context)
    return result


def _has_joint(plant, name, instance) -> bool:
    return plant.HasJointNamed(name) if instance is None else plant.HasJointNamed(name, instance)


def _joint(plant, name, instance):
    return plant.GetJointByName(name) if instance is None else plant.GetJointByName(name, instance)
