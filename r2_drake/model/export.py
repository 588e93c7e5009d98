"""Writes an R2 variant as URDF or SDFormat, so other tools (RViz, Foxglove, MuJoCo, any URDF
parser) can load the robot. Drake 1.51 parses both formats but writes neither.

Everything comes from what `add_r2` reads: the description (`models/r2/r2c6.yaml`), the
variant's links and welded or coupled joints (`variants`), the actuation figures and the shapes
of `geometry.link_shapes`. The file describes the controllers' rigid model
(`add_r2(series_elastic=False)`), standing on the stanchion like `add_r2`'s default base, or
floating (rooted at r2/robot_world, for a viewer that poses it from a log):

- a series-elastic joint is ONE revolute joint under its source name; its motor rotor, gear and
  spring figures are in an XML comment before it (a spring between parent and child, which is
  all URDF/SDFormat can say, would be a different physics); its actuator has Drake's
  `drake:gear_ratio` and a zero `drake:rotor_inertia`, as in the rigid model;
- a coupled joint (hand distal joints, gripper jaws) is a mimic of its driver (multiplier 1,
  URDF `<mimic>`, SDFormat `<drake:mimic>`), unactuated;
- `no_hands` finger joints are fixed joints at the relaxed angle;
- capsules (not in URDF) are a cylinder and two end spheres there, native in SDFormat;
- effort and velocity limits are the actuation group's torque and velocity limits (`add_r2`'s
  plant has none: the controllers and the Multi-Loop apply them).
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Capsule, Sphere
from pydrake.math import RigidTransform, RollPitchYaw

from r2_drake.errors import ConfigError
from r2_drake.model import variants
from r2_drake.model.actuation import ActuationConfig, load_actuation
from r2_drake.model.builder import X_WORLD_ROBOT_BASE, is_moving, joint_pose
from r2_drake.model.description import JointDescription, RobotDescription, load_r2c6
from r2_drake.model.geometry import (
    CONTACT_DISSIPATION,
    CONTACT_FRICTION,
    CONTACT_RELAXATION_TIME,
    CONTACT_STIFFNESS,
    DARK,
    GOLD,
    WHITE,
    LinkShape,
    link_shapes,
)

FORMATS = ("urdf", "sdf")
DRAKE_NS = "http://drake.mit.edu"
BASE_LINK = "r2/robot_base"
MODEL_NAME = "r2"  # add_r2's model instance name, so scoped names match
WORLD_JOINT = "world_welds_to_" + variants.ROOT_LINK
_MATERIALS = {tuple(WHITE): "r2_white", tuple(GOLD): "r2_gold", tuple(DARK): "r2_dark"}


def _f(x) -> str:
    return repr(float(x))


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def _rpy(X: RigidTransform) -> np.ndarray:
    return RollPitchYaw(X.rotation()).vector()


def _root_pose(description: RobotDescription) -> RigidTransform:
    """X_W(robot_world) that puts r2/robot_base where `add_r2` welds it."""
    joint = next(j for j in description.joints
                 if j.parent == variants.ROOT_LINK and j.child == BASE_LINK)
    return X_WORLD_ROBOT_BASE @ RigidTransform(RollPitchYaw(joint.rpy), joint.xyz).inverse()


def _series_elastic_note(joint: JointDescription, actuation: ActuationConfig) -> str | None:
    group = actuation.group_of(joint.name)
    if not group.series_elastic:
        return None
    return (f" series-elastic in r2_drake's simulation: {joint.name}/motor (rotor_inertia "
            f"{group.rotor_inertia} kg m^2 motor side, gear_ratio {group.gear_ratio}) + "
            f"{joint.name}/flange ({actuation.flange_mass} kg) + {joint.name}/spring "
            f"(spring_stiffness {group.spring_stiffness} N m/rad, spring_damping "
            f"{group.spring_damping} N m s/rad); exported as the controllers' one rigid joint ")


def _parts(variant: str):
    description, actuation = load_r2c6(), load_actuation()
    links = variants.links_of(description, variant)
    link_set = set(links)
    joints = [j for j in description.joints if j.parent in link_set and j.child in link_set]
    return description, actuation, links, joints, link_shapes(description, links)


def _sub(parent, tag, text=None, **attrib) -> ET.Element:
    element = ET.SubElement(parent, tag, {k: str(v) for k, v in attrib.items()})
    if text is not None:
        element.text = str(text)
    return element


def _header(variant: str) -> ET.Element:
    return ET.Comment(f" R2 (r2c6), variant {variant}: written by `r2-sim export` from "
                      "models/r2/r2c6.yaml and models/r2/actuation.yaml; do not edit ")


# --- URDF ------------------------------------------------------------------------------------

def urdf(variant: str, *, floating: bool = False) -> ET.ElementTree:
    """The variant as a URDF document (Drake's extensions in the drake: namespace); rooted at
    r2/robot_world when `floating`, else welded to a `world` link."""
    description, actuation, links, joints, shapes = _parts(variant)
    robot = ET.Element("robot", {"name": MODEL_NAME, "xmlns:drake": DRAKE_NS})
    robot.append(_header(variant))
    for rgba, name in _MATERIALS.items():
        _sub(_sub(robot, "material", name=name), "color", rgba=_v(rgba))
    if not floating:
        _sub(robot, "link", name="world")
        weld = _sub(robot, "joint", name=WORLD_JOINT, type="fixed")
        _sub(weld, "parent", link="world")
        _sub(weld, "child", link=variants.ROOT_LINK)
        X = _root_pose(description)
        _sub(weld, "origin", xyz=_v(X.translation()), rpy=_v(_rpy(X)))
    for name in links:
        _urdf_link(robot, description.link_by_name[name], [s for s in shapes if s.link == name])
    for joint in joints:
        _urdf_joint(robot, joint, variant, actuation)
    ET.indent(robot)
    return ET.ElementTree(robot)


def _urdf_link(robot, link, shapes: list[LinkShape]) -> None:
    element = _sub(robot, "link", name=link.name)
    inertial = _sub(element, "inertial")
    _sub(inertial, "origin", xyz=_v(link.com), rpy="0 0 0")
    _sub(inertial, "mass", value=_f(link.mass))
    ixx, iyy, izz, ixy, ixz, iyz = link.inertia
    _sub(inertial, "inertia", ixx=_f(ixx), ixy=_f(ixy), ixz=_f(ixz), iyy=_f(iyy), iyz=_f(iyz),
         izz=_f(izz))
    for s in shapes:
        visual_name = f"{s.name}/visual" if s.collision else s.name
        for name, X_BG, geometry in _urdf_geometries(visual_name, s.X_BG, s.shape):
            visual = _sub(element, "visual", name=name)
            _urdf_origin_geometry(visual, X_BG, geometry)
            _sub(visual, "material", name=_MATERIALS[tuple(s.color)])
        if not s.collision:
            continue
        for name, X_BG, geometry in _urdf_geometries(s.name, s.X_BG, s.shape):
            collision = _sub(element, "collision", name=name)
            _urdf_origin_geometry(collision, X_BG, geometry)
            _proximity(_sub(collision, "drake:proximity_properties"), attribute=True)


def _urdf_geometries(name, X_BG, shape):
    """(name, pose, (tag, attributes)) for each URDF primitive standing in for `shape`."""
    if isinstance(shape, Box):
        return [(name, X_BG, ("box", {"size": _v(shape.size())}))]
    if isinstance(shape, Sphere):
        return [(name, X_BG, ("sphere", {"radius": _f(shape.radius())}))]
    if isinstance(shape, Capsule):
        r, half = shape.radius(), shape.length() / 2
        return [(name, X_BG, ("cylinder", {"radius": _f(r), "length": _f(shape.length())}))] + [
            (f"{name}/end{i}", X_BG @ RigidTransform([0.0, 0.0, z]),
             ("sphere", {"radius": _f(r)}))
            for i, z in enumerate((-half, half))
        ]
    raise TypeError(f"shape {type(shape).__name__} has no export")


def _urdf_origin_geometry(element, X_BG, geometry) -> None:
    _sub(element, "origin", xyz=_v(X_BG.translation()), rpy=_v(_rpy(X_BG)))
    tag, attributes = geometry
    _sub(_sub(element, "geometry"), tag, **attributes)


def _proximity(element, *, attribute: bool) -> None:
    """Drake's contact properties of the builder's collision shapes."""
    values = {"mu_static": CONTACT_FRICTION.static_friction(),
              "mu_dynamic": CONTACT_FRICTION.dynamic_friction(),
              "hunt_crossley_dissipation": CONTACT_DISSIPATION,
              "point_contact_stiffness": CONTACT_STIFFNESS,
              "relaxation_time": CONTACT_RELAXATION_TIME}
    for key, value in values.items():
        if attribute:
            _sub(element, f"drake:{key}", value=_f(value))
        else:
            _sub(element, f"drake:{key}", _f(value))


def _joint_element(parent, joint: JointDescription, variant, actuation):
    """(the `joint` element, whether it moves) under `parent`, after the series-elastic note:
    the same in URDF and SDFormat."""
    moving = is_moving(joint, variant)
    note = _series_elastic_note(joint, actuation) if moving else None
    if note:
        parent.append(ET.Comment(note))
    return _sub(parent, "joint", name=joint.name, type="revolute" if moving else "fixed"), moving


def _urdf_joint(robot, joint: JointDescription, variant, actuation) -> None:
    element, moving = _joint_element(robot, joint, variant, actuation)
    _sub(element, "parent", link=joint.parent)
    _sub(element, "child", link=joint.child)
    X = joint_pose(joint, variant)
    _sub(element, "origin", xyz=_v(X.translation()), rpy=_v(_rpy(X)))
    if not moving:
        return
    group = actuation.group_of(joint.name)
    driver = variants.coupled_driver(joint.name)
    _sub(element, "axis", xyz=_v(joint.axis))
    _sub(element, "limit", lower=_f(joint.lower), upper=_f(joint.upper),
         effort=_f(0.0 if driver else group.torque_limit), velocity=_f(group.velocity_limit))
    _sub(element, "dynamics", damping=_f(joint.damping))
    if driver:
        _sub(element, "mimic", joint=driver, multiplier="1.0", offset="0.0")
        return
    transmission = _sub(robot, "transmission", name=f"{joint.name}/transmission")
    _sub(transmission, "type", "transmission_interface/SimpleTransmission")
    _sub(_sub(transmission, "joint", name=joint.name), "hardwareInterface",
         "hardware_interface/EffortJointInterface")
    actuator = _sub(transmission, "actuator", name=joint.name)
    _sub(actuator, "drake:gear_ratio", value=_f(group.gear_ratio))
    _sub(actuator, "drake:rotor_inertia", value=_f(_rigid_rotor_inertia(group)))


def _rigid_rotor_inertia(group) -> float:
    """As `add_r2(series_elastic=False)`: a series-elastic rotor sits behind its spring."""
    return 0.0 if group.series_elastic else group.rotor_inertia


# --- SDFormat --------------------------------------------------------------------------------

def sdf(variant: str, *, floating: bool = False) -> ET.ElementTree:
    """The variant as an SDFormat 1.9 model (each link posed relative to its parent link);
    free when `floating`, else welded to the world."""
    description, actuation, links, joints, shapes = _parts(variant)
    root = ET.Element("sdf", {"version": "1.9", "xmlns:drake": DRAKE_NS})
    root.append(_header(variant))
    model = _sub(root, "model", name=MODEL_NAME)
    X_root = RigidTransform() if floating else _root_pose(description)
    parent_pose = {variants.ROOT_LINK: ("__model__", X_root)}
    for joint in joints:
        parent_pose[joint.child] = (joint.parent, joint_pose(joint, variant))
    for name in links:
        _sdf_link(model, description.link_by_name[name], parent_pose[name],
                  [s for s in shapes if s.link == name])
    if not floating:
        weld = _sub(model, "joint", name=WORLD_JOINT, type="fixed")
        _sub(weld, "parent", "world")
        _sub(weld, "child", variants.ROOT_LINK)
    for joint in joints:
        _sdf_joint(model, joint, variant, actuation)
    ET.indent(root)
    return ET.ElementTree(root)


def _pose(parent, X: RigidTransform, relative_to: str | None = None) -> None:
    attributes = {} if relative_to is None else {"relative_to": relative_to}
    _sub(parent, "pose", f"{_v(X.translation())} {_v(_rpy(X))}", **attributes)


def _sdf_link(model, link, pose, shapes: list[LinkShape]) -> None:
    element = _sub(model, "link", name=link.name)
    _pose(element, pose[1], pose[0])
    inertial = _sub(element, "inertial")
    _pose(inertial, RigidTransform(link.com))
    _sub(inertial, "mass", _f(link.mass))
    inertia = _sub(inertial, "inertia")
    for key, value in zip(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), link.inertia, strict=True):
        _sub(inertia, key, _f(value))
    for s in shapes:
        visual = _sub(element, "visual", name=f"{s.name}/visual" if s.collision else s.name)
        _sdf_origin_geometry(visual, s.X_BG, s.shape)
        material = _sub(visual, "material")
        _sub(material, "diffuse", _v(s.color))
        if s.collision:
            collision = _sub(element, "collision", name=s.name)
            _sdf_origin_geometry(collision, s.X_BG, s.shape)
            _proximity(_sub(collision, "drake:proximity_properties"), attribute=False)


def _sdf_origin_geometry(element, X_BG, shape) -> None:
    _pose(element, X_BG)
    geometry = _sub(element, "geometry")
    if isinstance(shape, Box):
        _sub(_sub(geometry, "box"), "size", _v(shape.size()))
    elif isinstance(shape, Sphere):
        _sub(_sub(geometry, "sphere"), "radius", _f(shape.radius()))
    elif isinstance(shape, Capsule):
        capsule = _sub(geometry, "capsule")
        _sub(capsule, "radius", _f(shape.radius()))
        _sub(capsule, "length", _f(shape.length()))
    else:
        raise TypeError(f"shape {type(shape).__name__} has no export")


def _sdf_joint(model, joint: JointDescription, variant, actuation) -> None:
    element, moving = _joint_element(model, joint, variant, actuation)
    _sub(element, "parent", joint.parent)
    _sub(element, "child", joint.child)
    if not moving:
        return
    group = actuation.group_of(joint.name)
    driver = variants.coupled_driver(joint.name)
    axis = _sub(element, "axis")
    _sub(axis, "xyz", _v(joint.axis))
    limit = _sub(axis, "limit")
    for key, value in (("lower", joint.lower), ("upper", joint.upper),
                       ("effort", 0.0 if driver else group.torque_limit),
                       ("velocity", group.velocity_limit)):
        _sub(limit, key, _f(value))
    _sub(_sub(axis, "dynamics"), "damping", _f(joint.damping))
    if driver:
        _sub(element, "drake:mimic", joint=driver, multiplier="1.0", offset="0.0")
        return
    _sub(element, "drake:gear_ratio", _f(group.gear_ratio))
    _sub(element, "drake:rotor_inertia", _f(_rigid_rotor_inertia(group)))


def write(variant: str, fmt: str, out: Path, *, floating: bool = False) -> Path:
    """Write OUT/r2_VARIANT.urdf or .sdf and return its path."""
    variants.check_variant(variant)
    if fmt not in FORMATS:
        raise ConfigError(f"format {fmt!r} is unknown; allowed: {list(FORMATS)}")
    tree = (urdf if fmt == "urdf" else sdf)(variant, floating=floating)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"r2_{variant}.{fmt}"
    tree.write(path, encoding="utf-8", xml_declaration=True)
    return path
