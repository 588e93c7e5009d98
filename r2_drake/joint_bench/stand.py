"""The one-joint test stand: one R2 joint, its outboard load from the model, the rest locked.

With every other joint locked, the joint's parent is fixed in the world and everything
outboard of it is one rigid body. So the stand is an exact small plant: the joint frame J
welded at its world orientation in the chosen posture (gravity keeps its direction in J),
the joint itself (series-elastic: `NAME/motor` + flange + `NAME/spring`, as
`r2_drake.model.builder` makes it; rigid: one joint), and one link carrying the composite
spatial inertia of all outboard bodies (`MultibodyPlant.CalcSpatialInertia`). Names match
the full model's, so the plant systems' joint lookup is the same.

The stand has NO position limits: the bench measures the Multi-Loop's virtual hardstop on
its own (a real joint would also meet its mechanical stop).
"""

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    RevoluteJoint,
    RevoluteSpring,
    RotationalInertia,
    SpatialInertia,
    UnitInertia,
)

from r2_drake.errors import ConfigError
from r2_drake.model import add_r2
from r2_drake.model.actuation import ActuationConfig, ActuatorGroup
from r2_drake.model.posture import set_link_angles, source_joint_names
from r2_drake.plant.drive_index import actuator_names

_MOTOR, _SPRING = "/motor", "/spring"


@dataclasses.dataclass(frozen=True)
class StandJoint:
    """One joint as the stand sees it (SI units; J = the joint's frame on its parent)."""

    name: str
    group_name: str
    group: ActuatorGroup
    series_elastic: bool
    lower: float  # rad, the model's position limits
    upper: float  # rad
    damping: float  # N m s/rad, the rigid joint's own damping (0 for series-elastic)
    axis: np.ndarray  # unit axis in J
    R_WJ: np.ndarray  # 3x3, J's orientation in the world at the posture
    mass: float  # kg, everything outboard
    p_JoLcm_J: np.ndarray  # m, its centre of mass in J at joint angle 0
    I_LJo_J: np.ndarray  # kg m^2, its rotational inertia about Jo, in J, at joint angle 0

    @property
    def link_inertia(self) -> float:
        """Inertia about the joint axis [kg m^2] (the joint's effective inertia)."""
        return float(self.axis @ self.I_LJo_J @ self.axis)

    def gravity_torque_coefficients(self, gravity_W) -> tuple[float, float]:
        """(A, B) with the generalized gravity force tau_g(q) = A cos q + B sin q [N m]."""
        g_J = self.R_WJ.T @ np.asarray(gravity_W, dtype=float)
        c = self.p_JoLcm_J - self.axis * (self.axis @ self.p_JoLcm_J)  # off-axis part
        a = self.mass * self.axis @ np.cross(c, g_J)
        b = self.mass * self.axis @ np.cross(np.cross(self.axis, c), g_J)
        return float(a), float(b)

    def gravity_torque(self, angle: float, gravity_W) -> float:
        """tau_g at the link angle [N m]: the generalized gravity force on the joint."""
        a, b = self.gravity_torque_coefficients(gravity_W)
        return float(a * np.cos(angle) + b * np.sin(angle))

    def start_angle(self) -> float:
        """0 when it is well inside the limits, else the nearest angle a quarter range in."""
        quarter = 0.25 * (self.upper - self.lower)
        return float(np.clip(0.0, self.lower + quarter, self.upper - quarter))


def rest_angles(plant) -> dict[str, float]:
    """Every source joint at the angle nearest 0 inside its limits [rad]."""
    angles = {}
    for name in source_joint_names(plant):
        joint = plant.GetJointByName(name + _MOTOR if plant.HasJointNamed(name + _MOTOR)
                                     else name)
        angles[name] = float(np.clip(0.0, joint.position_lower_limits()[0],
                                     joint.position_upper_limits()[0]))
    return angles


def variant_for(joint_name: str) -> str:
    """The smallest model variant holding the joint (legs, no_hands or full)."""
    if "_leg/" in joint_name:
        return "legs"
    return "full" if "/hand/" in joint_name else "no_hands"


def stand_joint(joint_name: str, *, actuation: ActuationConfig,
                posture: dict[str, float] | None = None) -> StandJoint:
    """Extract `joint_name` and its outboard load from the R2 model.

    `posture` gives link angles [rad] of other joints; unnamed joints sit at the angle
    nearest 0 inside their limits. ValueError for a joint without an actuator.
    """
    plant = MultibodyPlant(0.0)
    add_r2(plant, variant=variant_for(joint_name), actuation=actuation)
    plant.Finalize()
    actuated = actuator_names(plant)
    if joint_name not in actuated:
        full = MultibodyPlant(0.0)
        add_r2(full, variant="full", actuation=actuation)
        full.Finalize()
        raise ConfigError(f"joint {joint_name!r} is not an actuated R2 joint; allowed: "
                          f"{actuator_names(full)}")
    series_elastic = plant.HasJointNamed(joint_name + _SPRING)
    motor = plant.GetJointByName(joint_name + _MOTOR if series_elastic else joint_name)
    outboard = plant.GetJointByName(joint_name + _SPRING) if series_elastic else motor
    context = plant.CreateDefaultContext()
    angles = rest_angles(plant)
    angles.update(posture or {})
    angles[joint_name] = 0.0  # the stand's zero (kinematics), which may lie outside the limits
    set_link_angles(plant, context, angles, within_limits=False)
    bodies = plant.GetBodiesKinematicallyAffectedBy([outboard.index()])
    frame_L = outboard.frame_on_child()
    M = plant.CalcSpatialInertia(context, frame_L, bodies)
    X_WJ = motor.frame_on_parent().CalcPoseInWorld(context)
    return StandJoint(
        name=joint_name, group_name=actuation.group_name_of(joint_name),
        group=actuation.group_of(joint_name), series_elastic=series_elastic,
        lower=float(motor.position_lower_limits()[0]),
        upper=float(motor.position_upper_limits()[0]),
        damping=0.0 if series_elastic else float(motor.default_damping()),
        axis=np.array(motor.revolute_axis()), R_WJ=X_WJ.rotation().matrix(),
        mass=float(M.get_mass()), p_JoLcm_J=np.array(M.get_com()),
        I_LJo_J=M.CalcRotationalInertia().CopyToFullMatrix3())


def add_stand(plant: MultibodyPlant, stand: StandJoint, actuation: ActuationConfig):
    """Add the stand to an unfinalized plant; returns its model instance."""
    instance = plant.AddModelInstance("stand")
    frame_J = plant.AddFrame(FixedOffsetFrame(
        f"{stand.name}/frame", plant.world_frame(),
        RigidTransform(RotationMatrix(stand.R_WJ), np.zeros(3))))
    inertia = _link_inertia(stand)
    link = plant.AddRigidBody(f"{stand.name}/link", instance, inertia)
    group = stand.group
    if stand.series_elastic:
        flange = plant.AddRigidBody(
            f"{stand.name}/flange", instance, SpatialInertia.MakeFromCentralInertia(
                actuation.flange_mass, np.zeros(3),
                RotationalInertia(*(3 * [actuation.flange_inertia]))))
        driven = plant.AddJoint(RevoluteJoint(
            stand.name + _MOTOR, frame_J, flange.body_frame(), stand.axis, 0.0))
        spring = plant.AddJoint(RevoluteJoint(
            stand.name + _SPRING, flange.body_frame(), link.body_frame(), stand.axis,
            group.spring_damping))
        plant.AddForceElement(RevoluteSpring(spring, 0.0, group.spring_stiffness))
    else:
        driven = plant.AddJoint(RevoluteJoint(
            stand.name, frame_J, link.body_frame(), stand.axis, stand.damping))
    actuator = plant.AddJointActuator(stand.name, driven)
    actuator.set_default_gear_ratio(group.gear_ratio)
    actuator.set_default_rotor_inertia(group.rotor_inertia)
    return instance


def _link_inertia(stand: StandJoint) -> SpatialInertia:
    """The composite spatial inertia about the link origin (= Jo at joint angle 0)."""
    G = stand.I_LJo_J / stand.mass
    unit = UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])
    return SpatialInertia(stand.mass, stand.p_JoLcm_J, unit)
