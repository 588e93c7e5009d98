"""R2's own simple visual and collision shapes, sized from the link frames.

Visuals: a capsule from each link's origin to each child joint's origin, plus a sphere of
water-like density at the centre of mass of every link heavier than 1 kg; the legs and upper
arms gold, the rest white, as R2 is painted. Collisions only where contact matters: gripper
jaws, palms and fingertips (handrails, the whiteboard and the pen are the world's).
"""

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    Capsule,
    CollisionFilterDeclaration,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction

from r2_drake.model.description import RobotDescription

WHITE = np.array([0.93, 0.93, 0.90, 1.0])
GOLD = np.array([0.80, 0.64, 0.25, 1.0])
DARK = np.array([0.25, 0.25, 0.28, 1.0])
_DENSITY = 1000.0  # kg/m^3, for sizing the centre-of-mass spheres only
_FRICTION = CoulombFriction(0.8, 0.6)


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


def register_geometry(plant, instance, description: RobotDescription, links: list[str]) -> None:
    link_set = set(links)
    for name in links:
        body = plant.GetBodyByName(name, instance)
        color, radius = _color(name), _radius(name)
        for joint in description.children_of[name]:
            p = np.asarray(joint.xyz)
            if joint.child in link_set and np.linalg.norm(p) > 0.01:
                plant.RegisterVisualGeometry(
                    body, _segment_pose(p), Capsule(radius, np.linalg.norm(p)),
                    f"{name}/segment/{joint.name}", color,
                )
        link = description.link_by_name[name]
        if link.mass > 1.0:
            r = (3.0 * link.mass / (4.0 * np.pi * _DENSITY)) ** (1.0 / 3.0)
            plant.RegisterVisualGeometry(
                body, RigidTransform(link.com), Sphere(r), f"{name}/mass", color
            )
        for shape_name, X_BG, shape in _contact_shapes(name):
            plant.RegisterVisualGeometry(body, X_BG, shape, f"{name}/{shape_name}/visual", DARK)
            plant.RegisterCollisionGeometry(
                body, X_BG, shape, f"{name}/{shape_name}", _proximity()
            )


def _proximity() -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(dissipation=2.0, point_stiffness=2e5, friction=_FRICTION, properties=props)
    return props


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
