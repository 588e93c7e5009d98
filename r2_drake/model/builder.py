"""Adds R2 to a MultibodyPlant: links, joints, actuators, series-elastic springs, couplers.

A series-elastic source joint NAME becomes two joints on the same axis: `NAME/motor` (parent
to a light flange `NAME/flange`, actuated, the rotor inertia reflected through the gear ratio)
and `NAME/spring` (flange to child, a `RevoluteSpring` with damping). The link angle is
motor + spring. With `series_elastic=False` (the controllers' internal model) every source
joint is one rigid joint; a series-elastic joint then carries no rotor inertia, because its
rotor sits behind the spring and is the torque loop's business, not the link dynamics'.
"""

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    ModelInstanceIndex,
    RevoluteJoint,
    RevoluteSpring,
    RotationalInertia,
    SpatialInertia,
    WeldJoint,
)

from r2_drake.errors import ConfigError
from r2_drake.model import variants
from r2_drake.model.actuation import ActuationConfig, load_actuation
from r2_drake.model.description import JointDescription, RobotDescription, load_r2c6
from r2_drake.model.geometry import register_geometry

# r2/robot_base hangs head-down from r2/robot_world in the source: this pose stands R2 upright
# with r2/robot_world at the world origin.
X_WORLD_ROBOT_BASE = RigidTransform(RollPitchYaw(0.0, np.pi, np.pi), [0.0, 0.0, 0.0])


def add_r2(
    plant: MultibodyPlant,
    *,
    variant: str = "full",
    series_elastic: bool = True,
    base_frame: str | None = "r2/robot_base",
    X_WB: RigidTransform | None = None,
    actuation: ActuationConfig | None = None,
    model_name: str = "r2",
    description: RobotDescription | None = None,
) -> ModelInstanceIndex:
    """Add R2 to an unfinalized `plant` and return its model instance.

    `base_frame` is welded to the world at `X_WB` (default: upright on the stanchion for
    `r2/robot_base`, identity for any other frame); `None` leaves the robot floating.
    Couplers (hand distal joints, gripper jaws) need a discrete SAP plant; a continuous plant
    gets the coupled joints as free, unactuated joints.
    """
    description = description or load_r2c6()
    actuation = actuation or load_actuation()
    links = variants.links_of(description, variant)
    if base_frame is not None and base_frame not in links:
        raise ConfigError(
            f"base_frame {base_frame!r} is not a link of variant {variant!r}; "
            f"allowed: None or one of {sorted(links)}"
        )
    instance = plant.AddModelInstance(model_name)
    link_set = set(links)
    for name in links:
        link = description.link_by_name[name]
        inertia = RotationalInertia(*link.inertia)
        plant.AddRigidBody(
            name, instance, SpatialInertia.MakeFromCentralInertia(link.mass, link.com, inertia)
        )
    joints = [j for j in description.joints if j.parent in link_set and j.child in link_set]
    for joint in joints:
        _add_joint(plant, instance, joint, variant, series_elastic, actuation)
    if plant.time_step() > 0:
        _add_couplers(plant, instance, joints, variant)
    if base_frame is not None:
        if X_WB is None:
            X_WB = X_WORLD_ROBOT_BASE if base_frame == "r2/robot_base" else RigidTransform()
        plant.WeldFrames(
            plant.world_frame(), plant.GetFrameByName(base_frame, instance), X_WB
        )
    if plant.geometry_source_is_registered():
        register_geometry(plant, instance, description, links)
    return instance


def _add_joint(plant, instance, joint: JointDescription, variant, series_elastic, actuation):
    parent = plant.GetBodyByName(joint.parent, instance)
    child = plant.GetBodyByName(joint.child, instance)
    X_PJ = joint_pose(joint, variant)
    if not is_moving(joint, variant):
        plant.AddJoint(WeldJoint(joint.name, parent.body_frame(), child.body_frame(), X_PJ))
        return
    frame_J = plant.AddFrame(FixedOffsetFrame(f"{joint.name}/frame", parent.body_frame(), X_PJ))
    group = actuation.group_of(joint.name)
    if group.series_elastic and series_elastic:
        flange = plant.AddRigidBody(
            f"{joint.name}/flange",
            instance,
            SpatialInertia.MakeFromCentralInertia(
                actuation.flange_mass, [0.0, 0.0, 0.0],
                RotationalInertia(*(3 * [actuation.flange_inertia])),
            ),
        )
        motor = plant.AddJoint(
            RevoluteJoint(f"{joint.name}/motor", frame_J, flange.body_frame(), joint.axis, 0.0)
        )
        motor.set_position_limits([joint.lower], [joint.upper])
        motor.set_default_angle(_default_angle(joint))
        spring = plant.AddJoint(
            RevoluteJoint(
                f"{joint.name}/spring", flange.body_frame(), child.body_frame(), joint.axis,
                group.spring_damping,
            )
        )
        plant.AddForceElement(RevoluteSpring(spring, 0.0, group.spring_stiffness))
        _add_actuator(plant, joint.name, motor, group.gear_ratio, group.rotor_inertia)
        return
    rigid = plant.AddJoint(
        RevoluteJoint(joint.name, frame_J, child.body_frame(), joint.axis, joint.damping)
    )
    rigid.set_position_limits([joint.lower], [joint.upper])
    rigid.set_default_angle(_default_angle(joint))
    if variants.coupled_driver(joint.name) is None:
        rotor_inertia = 0.0 if group.series_elastic else group.rotor_inertia
        _add_actuator(plant, joint.name, rigid, group.gear_ratio, rotor_inertia)


def is_moving(joint: JointDescription, variant: str) -> bool:
    """A revolute joint that this variant does not weld."""
    return joint.type == "revolute" and variants.welded_angle(joint.name, variant) is None


def joint_pose(joint: JointDescription, variant: str) -> RigidTransform:
    """The child's pose in the parent at zero angle, at the welded angle where welded."""
    X_PJ = RigidTransform(RollPitchYaw(joint.rpy), joint.xyz)
    welded = variants.welded_angle(joint.name, variant) if joint.type == "revolute" else None
    return X_PJ if welded is None else X_PJ @ RigidTransform(_axis_rotation(joint.axis, welded))


def _default_angle(joint: JointDescription) -> float:
    """0, or the nearest limit where 0 is outside the range (some arm joints)."""
    return float(np.clip(0.0, joint.lower, joint.upper))


def _add_actuator(plant, name, joint, gear_ratio, rotor_inertia):
    actuator = plant.AddJointActuator(name, joint)
    actuator.set_default_gear_ratio(gear_ratio)
    actuator.set_default_rotor_inertia(rotor_inertia)


def _add_couplers(plant, instance, joints, variant):
    for joint in joints:
        driver = variants.coupled_driver(joint.name)
        if driver is None or joint.type != "revolute":
            continue
        if variants.welded_angle(joint.name, variant) is not None:
            continue
        plant.AddCouplerConstraint(
            plant.GetJointByName(joint.name, instance),
            plant.GetJointByName(driver, instance),
            1.0,
        )


def _axis_rotation(axis, angle) -> RotationMatrix:
    return RotationMatrix(AngleAxis(angle, np.asarray(axis, dtype=float) / np.linalg.norm(axis)))
