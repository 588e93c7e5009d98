"""R2's own simple visual and collision shapes, sized from the link frames.

Visuals: a capsule from each link's origin to each child joint's origin (the limbs), boxes
for the bodies whose mass is not along a chain (pelvis, torso, backpack, head), each around
its link's centre of mass and sized from the neighbouring joint frames; the legs and upper
arms gold, the rest white, as R2 is painted. Collisions only where contact matters: gripper
jaws, palms and fingertips (handrails, the whiteboard and the pen are the world's). Links
under `objects/` (the ARGOS support point) carry no shape.
"""

import dataclasses

import numpy as np
from pydrake.geometry import Box, Capsule, CollisionFilterDeclaration, Shape, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction

from r2_drake.model.contact_material import contact_material
from r2_drake.model.description import RobotDescription

WHITE = np.array([0.93, 0.93, 0.90, 1.0])
GOLD = np.array([0.80, 0.64, 0.25, 1.0])
DARK = np.array([0.25, 0.25, 0.28, 1.0])
# Body boxes: (size x, y, z) in m, in the link frame, centred at the link's centre of mass
# (shoulders 0.2 m apart and 0.41 m above the waist joint, the legs' bases 0.1 m apart).
_BODY_BOXES = {
    "r2/waist_center": ((0.24, 0.30, 0.40), WHITE),
    "r2/backpack": ((0.16, 0.34, 0.40), WHITE),
    "r2/pelvis": ((0.18, 0.24, 0.10), WHITE),
    "r2/head": ((0.16, 0.20, 0.17), GOLD),
}
CONTACT_FRICTION = CoulombFriction(0.8, 0.6)  # static, dynamic
CONTACT_DISSIPATION = 2.0  # s/m, Hunt-Crossley
CONTACT_STIFFNESS = 2e5  # N/m, point contact
# s, SAP's Kelvin-Voigt dissipation (SAP ignores the Hunt-Crossley figure): c = k tau = 200 N
# s/m, the Hunt-Crossley d k x at a 0.5 mm press. Unset, SceneGraph's 0.1 s (c = 2e4 N s/m)
# would make every touch a one-step damper impact (c v at the first contact step).
CONTACT_RELAXATION_TIME = 1e-3


def _color(link: str) -> np.ndarray:
    if "_leg" in link or "upper_arm" in link or "shoulder_pitch" in link:
        return GOLD
    if "gripper" in link or "hand" in link or "thumb" in link or "_index" in link:
        return DARK
    return WHITE


def _radius(link: str) -> float:
    if any(f in link for f in ("thumb", "index", "middle", "ring", "little")):
        return 0.007
    if "gripper" in link:
        return 0.012
    if "_leg" in link or "_hip" in link or "_knee" in link or "_ankle" in link:
        return 0.045
    return 0.035


def _segment_pose(p: np.ndarray) -> RigidTransform:
    """Pose of a capsule (axis +z) centred between the origin and p."""
    z = p / np.linalg.norm(p)
    return RigidTransform(RotationMatrix.MakeFromOneVector(z, 2), p / 2)


@dataclasses.dataclass(frozen=True)
class LinkShape:
    """One shape on a link: what `register_geometry` adds and what the exporters write."""

    link: str
    name: str  # the geometry's name in SceneGraph
    X_BG: RigidTransform  # pose in the link frame
    shape: Shape  # Box, Capsule or Sphere
    color: np.ndarray  # rgba
    collision: bool  # also a collision shape (with CONTACT_* properties)


def link_shapes(description: RobotDescription, links: list[str]) -> list[LinkShape]:
    """Every shape of the given links, in registration order."""
    link_set = set(links)
    shapes = []
    for name in links:
        if name.startswith("r2/objects/"):
            continue
        color, radius = _color(name), _radius(name)
        for joint in description.children_of[name]:
            p = np.asarray(joint.xyz)
            if joint.child in link_set and np.linalg.norm(p) > 0.01:
                shapes.append(LinkShape(
                    name, f"{name}/segment/{joint.name}", _segment_pose(p),
                    Capsule(radius, np.linalg.norm(p)), color, False,
                ))
        if name in _BODY_BOXES:
            size, body_color = _BODY_BOXES[name]
            shapes.append(LinkShape(name, f"{name}/body",
                                    RigidTransform(description.link_by_name[name].com),
                                    Box(*size), body_color, False))
        for shape_name, X_BG, shape in _contact_shapes(name):
            shapes.append(LinkShape(name, f"{name}/{shape_name}", X_BG, shape, DARK, True))
    return shapes


def register_geometry(plant, instance, description: RobotDescription, links: list[str]) -> None:
    for s in link_shapes(description, links):
        body = plant.GetBodyByName(s.link, instance)
        if not s.collision:
            plant.RegisterVisualGeometry(body, s.X_BG, s.shape, s.name, s.color)
            continue
        plant.RegisterVisualGeometry(body, s.X_BG, s.shape, f"{s.name}/visual", s.color)
        plant.RegisterCollisionGeometry(body, s.X_BG, s.shape, s.name, contact_material(
            stiffness=CONTACT_STIFFNESS, dissipation=CONTACT_DISSIPATION,
            friction=CONTACT_FRICTION, relaxation_time=CONTACT_RELAXATION_TIME))


def _contact_shapes(link: str):
    # Thin jaw plates whose inner faces clear a 0.032 m handrail bar by 3.5 mm at a jaw angle
    # of 0 (more when opened to negative angles).
    if link.endswith("gripper/jaw_left"):
        return [("jaw", RigidTransform([0.005, 0.0, 0.025]), Box(0.004, 0.04, 0.05))]
    if link.endswith("gripper/jaw_right"):
        return [("jaw", RigidTransform([-0.005, 0.0, 0.025]), Box(0.004, 0.04, 0.05))]
    if link.endswith("_palm"):
        return [("palm", RigidTransform([0.05, 0.0, 0.0]), Box(0.09, 0.08, 0.03))]
    if link.endswith("_tip") and "leg" not in link:
        return [("fingertip", RigidTransform(), Sphere(0.008))]
    return []


def exclude_self_collisions(plant, scene_graph, instance) -> None:
    """R2's own collision shapes never touch each other (the hands are coarse)."""
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(plant.CollectRegisteredGeometries(bodies))
    )
