"""A whiteboard marker held in a gripper: a light cylinder welded to the gripper's tip frame.

The pen lies along the holder frame's +z (a gripper tip's z points out of the jaws), with
`grip_depth` of it between the jaws (behind the tip frame) and `protrusion` beyond. Its only
collision geometry is a small sphere at the writing end, so it touches the board and nothing
else; the sphere's far surface is the writing point, frame `pen_tip` (z along the pen).
Contact is SAP point contact with a felt-tip's compliance and low friction. Values and
reasons: models/README.md, "Draw experiment".
"""

import dataclasses

from pydrake.geometry import Cylinder, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    ModelInstanceIndex,
    SpatialInertia,
    WeldJoint,
)

from r2_drake.errors import ConfigError
from r2_drake.model.contact_material import contact_material

PEN_MODEL = "pen"
PEN_BODY = "pen"
PEN_TIP_FRAME = "pen_tip"


@dataclasses.dataclass(frozen=True)
class PenConfig:
    length: float = 0.14  # m, whole marker
    radius: float = 0.009  # m, barrel
    protrusion: float = 0.10  # m, writing point beyond the holder frame, along its +z
    mass: float = 0.02  # kg
    tip_radius: float = 0.003  # m, the felt tip's contact sphere
    point_stiffness: float = 2.0e4  # N/m, felt tip's compliance (point contact)
    dissipation: float = 5.0  # s/m, Hunt-Crossley (point contact; TAMSI/Lagged/Similar only)
    # s, Kelvin-Voigt (SAP ignores `dissipation`): c = k tau = 20 N s/m, the Hunt-Crossley
    # figure's d k x at a 0.2 mm press; unset, SceneGraph's default 0.1 s would apply.
    relaxation_time: float = 0.001
    friction: float = 0.1  # unitless, felt on melamine, static = dynamic

    def check(self) -> None:
        for field in ("length", "radius", "protrusion", "mass", "tip_radius",
                      "point_stiffness"):
            value = getattr(self, field)
            if not value > 0:
                raise ConfigError(f"pen.{field} = {value}; must be > 0")
        if not self.protrusion < self.length:
            raise ConfigError(f"pen.protrusion = {self.protrusion} m; must be < length = "
                              f"{self.length} m (part of the pen is held)")
        if not 2 * self.tip_radius <= self.protrusion:
            raise ConfigError(f"pen.tip_radius = {self.tip_radius} m; must be <= protrusion / 2")
        for field in ("dissipation", "relaxation_time", "friction"):
            if not getattr(self, field) >= 0:
                raise ConfigError(f"pen.{field} = {getattr(self, field)}; must be >= 0")


def add_pen(plant, holder_frame, config: PenConfig = PenConfig()) -> ModelInstanceIndex:
    """Weld a pen to `holder_frame` (e.g. `r2/left_leg/gripper/tip`) of an unfinalized plant;
    returns the pen's model instance (body `pen`, frame `pen_tip`)."""
    config.check()
    if plant.is_finalized():
        raise ValueError("add_pen: the plant is finalized; add the pen before Finalize()")
    instance = plant.AddModelInstance(PEN_MODEL)
    centre = config.protrusion - config.length / 2  # barrel centre on the holder's z
    M_BBo = SpatialInertia.SolidCylinderWithMass(
        config.mass, config.radius, config.length, [0.0, 0.0, 1.0]).Shift([0.0, 0.0, -centre])
    body = plant.AddRigidBody(PEN_BODY, instance, M_BBo)
    plant.AddJoint(WeldJoint("pen_weld", holder_frame, body.body_frame(), RigidTransform()))
    X_BT = RigidTransform([0.0, 0.0, config.protrusion])
    plant.AddFrame(FixedOffsetFrame(PEN_TIP_FRAME, body.body_frame(), X_BT))
    if plant.geometry_source_is_registered():
        X_BC = RigidTransform([0.0, 0.0, centre])
        barrel = Cylinder(config.radius, config.length - config.tip_radius)
        plant.RegisterVisualGeometry(body, X_BC, barrel, "barrel", [0.1, 0.2, 0.8, 1.0])
        X_BS = RigidTransform([0.0, 0.0, config.protrusion - config.tip_radius])
        tip = Sphere(config.tip_radius)
        plant.RegisterVisualGeometry(body, X_BS, tip, "tip_visual", [0.05, 0.05, 0.3, 1.0])
        plant.RegisterCollisionGeometry(body, X_BS, tip, "tip", contact_material(
            stiffness=config.point_stiffness, dissipation=config.dissipation,
            friction=CoulombFriction(config.friction, config.friction),
            relaxation_time=config.relaxation_time))
    return instance
