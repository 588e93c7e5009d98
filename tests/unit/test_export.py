"""`r2-sim export`: the written URDF and SDFormat, read back by yourdfpy and by Drake's own
parser, against `add_r2(series_elastic=False)`: joints, limits, masses, actuators, couplers and
the zero-angle world pose of every link (gripper tips, palms, head among them) to 1e-9."""

import contextlib
import io
import tempfile
import unittest
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import yourdfpy
from pydrake.geometry import Box, Role, Sphere
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.cli import main
from r2_drake.io.mcap_log import McapRunLog, read_messages
from r2_drake.io.mcap_logger_system import McapLogger
from r2_drake.model import add_r2
from r2_drake.model.actuation import load_actuation
from r2_drake.model.export import WORLD_JOINT, write

TIME_STEP = 2e-4  # s, a discrete SAP plant, so the builder adds its couplers
TOL = 1e-9  # m, rad, kg
KEY_FRAMES = {
    "legs": ["r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip"],
    "full": ["r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip", "r2/left_palm",
             "r2/right_palm", "r2/head"],
}
KEY_FRAMES["no_hands"] = KEY_FRAMES["full"]
BUILDER_WELD = "world_welds_to_r2/robot_base"
# Source joints driven through a series-elastic actuator, per variant (paper: legs 2 x 7,
# waist 1, arms 2 x 5).
SERIES_ELASTIC_JOINTS = {"legs": 14, "full": 25}


class ExportCase(unittest.TestCase):
    def setUp(self):
        tmp = tempfile.TemporaryDirectory()
        self.addCleanup(tmp.cleanup)
        self.dir = Path(tmp.name)


def _finalized(fill) -> tuple[MultibodyPlant, object]:
    plant = MultibodyPlant(TIME_STEP)
    fill(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    for joint in _joints(plant).values():
        if joint.num_positions() == 1:  # every revolute joint at zero, also outside its limits
            joint.set_angle(context, 0.0)
    return plant, context


def _builder(variant):
    return _finalized(lambda plant: add_r2(plant, variant=variant, series_elastic=False))


def _parsed(path: Path):
    return _finalized(lambda plant: Parser(plant).AddModels(str(path)))


def _joints(plant) -> dict:
    joints = (plant.get_joint(i) for i in plant.GetJointIndices())
    return {j.name(): j for j in joints}


def _bodies(plant) -> dict:
    bodies = (plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies()))
    return {b.name(): b for b in bodies}


class DrakeReadsTheExportTest(ExportCase):
    """Drake's parser makes the builder's rigid plant from the URDF and from the SDFormat."""

    def _check(self, variant, fmt):
        path = write(variant, fmt, self.dir)
        built, built_context = _builder(variant)
        parsed, parsed_context = _parsed(path)
        built_joints, parsed_joints = _joints(built), _joints(parsed)
        self.assertEqual(built_joints.pop(BUILDER_WELD).parent_body().name(), "world")
        self.assertEqual(parsed_joints.pop(WORLD_JOINT).parent_body().name(), "world")
        self.assertEqual(sorted(parsed_joints), sorted(built_joints))
        for name, built_joint in built_joints.items():
            joint = parsed_joints[name]
            self.assertEqual(joint.type_name(), built_joint.type_name(), name)
            self.assertEqual((joint.parent_body().name(), joint.child_body().name()),
                             (built_joint.parent_body().name(), built_joint.child_body().name()))
            if joint.num_positions() == 1:
                np.testing.assert_allclose(
                    [joint.position_lower_limits()[0], joint.position_upper_limits()[0],
                     joint.default_damping()],
                    [built_joint.position_lower_limits()[0],
                     built_joint.position_upper_limits()[0], built_joint.default_damping()],
                    rtol=0, atol=TOL, err_msg=name)
        self.assertEqual(parsed.num_positions(), built.num_positions())
        self.assertEqual(len(parsed.GetConstraintIds()), len(built.GetConstraintIds()))
        self._check_actuators(built, parsed)
        built_bodies, parsed_bodies = _bodies(built), _bodies(parsed)
        self.assertEqual(sorted(parsed_bodies), sorted(built_bodies))
        self.assertAlmostEqual(
            sum(b.get_mass(parsed_context) for b in parsed_bodies.values()),
            sum(b.get_mass(built_context) for b in built_bodies.values()), delta=TOL)
        for name, body in built_bodies.items():
            X_built = built.EvalBodyPoseInWorld(built_context, body)
            X_parsed = parsed.EvalBodyPoseInWorld(parsed_context, parsed_bodies[name])
            np.testing.assert_allclose(X_parsed.GetAsMatrix4(), X_built.GetAsMatrix4(),
                                       rtol=0, atol=TOL, err_msg=name)
            M_built = body.CalcSpatialInertiaInBodyFrame(built_context).CopyToFullMatrix6()
            M_parsed = parsed_bodies[name].CalcSpatialInertiaInBodyFrame(
                parsed_context).CopyToFullMatrix6()
            np.testing.assert_allclose(M_parsed, M_built, rtol=0, atol=TOL, err_msg=name)
        for name in KEY_FRAMES[variant]:
            self.assertIn(name, parsed_bodies)

    def _check_actuators(self, built, parsed):
        groups = load_actuation()
        built_actuators = {built.get_joint_actuator(i).name(): built.get_joint_actuator(i)
                           for i in built.GetJointActuatorIndices()}
        parsed_actuators = {parsed.get_joint_actuator(i).name(): parsed.get_joint_actuator(i)
                            for i in parsed.GetJointActuatorIndices()}
        self.assertEqual(sorted(parsed_actuators), sorted(built_actuators))
        for name, actuator in parsed_actuators.items():
            built_actuator = built_actuators[name]
            self.assertEqual(actuator.joint().name(), built_actuator.joint().name())
            self.assertEqual(actuator.default_gear_ratio(), built_actuator.default_gear_ratio())
            self.assertEqual(actuator.default_rotor_inertia(),
                             built_actuator.default_rotor_inertia(), name)
            group = groups.group_of(actuator.joint().name())
            self.assertEqual(actuator.effort_limit(), group.torque_limit, name)
            self.assertEqual(actuator.joint().velocity_upper_limits()[0], group.velocity_limit)

    def test_urdf(self):
        for variant in ("legs", "full", "no_hands"):
            with self.subTest(variant=variant):
                self._check(variant, "urdf")

    def test_sdf(self):
        for variant in ("legs", "full", "no_hands"):
            with self.subTest(variant=variant):
                self._check(variant, "sdf")


def _geometries(fill) -> dict:
    """Role -> {geometry name: (body, shape type, X_BG)} of a plant with a SceneGraph."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
    fill(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    found = {}
    for role in (Role.kProximity, Role.kIllustration):
        found[role] = {
            inspector.GetName(g): (plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name(),
                                   inspector.GetShape(g).__class__.__name__,
                                   inspector.GetPoseInFrame(g).GetAsMatrix4(),
                                   _size(inspector.GetShape(g)))
            for g in inspector.GetAllGeometryIds(role)
        }
    found["contact"] = {
        inspector.GetName(g): _contact(inspector.GetProximityProperties(g))
        for g in inspector.GetAllGeometryIds(Role.kProximity)
    }
    return found


def _contact(props) -> list[float]:
    """Friction (static, dynamic), Hunt-Crossley dissipation, point stiffness."""
    friction = props.GetProperty("material", "coulomb_friction")
    return [friction.static_friction(), friction.dynamic_friction(),
            props.GetProperty("material", "hunt_crossley_dissipation"),
            props.GetProperty("material", "point_contact_stiffness")]


def _size(shape) -> list[float]:
    """Box: its size; Sphere: [radius]; Capsule, Cylinder: [radius, length]."""
    if isinstance(shape, Box):
        return list(shape.size())
    if isinstance(shape, Sphere):
        return [shape.radius()]
    return [shape.radius(), shape.length()]


class GeometryTest(ExportCase):
    """The builder's shapes, on the same links at the same poses; URDF capsules as a cylinder
    between two spheres."""

    def _compare(self, built: dict, parsed: dict, names=None):
        for name in names or built:
            self.assertIn(name, parsed)
            body, shape, X, size = built[name]
            self.assertEqual(parsed[name][:2], (body, shape), name)
            np.testing.assert_allclose(parsed[name][2], X, rtol=0, atol=TOL, err_msg=name)
            np.testing.assert_allclose(parsed[name][3], size, rtol=0, atol=TOL, err_msg=name)

    def test_sdf_shapes_are_the_builders(self):
        for variant in ("legs", "full"):
            with self.subTest(variant=variant):
                built = _geometries(lambda p, v=variant: add_r2(p, variant=v,
                                                                series_elastic=False))
                path = write(variant, "sdf", self.dir)
                parsed = _geometries(lambda p, f=path: Parser(p).AddModels(str(f)))
                for role in (Role.kProximity, Role.kIllustration):
                    self.assertEqual(sorted(parsed[role]), sorted(built[role]))
                    self._compare(built[role], parsed[role])
                self.assertEqual(parsed["contact"], built["contact"])

    def test_urdf_shapes_are_the_builders(self):
        built = _geometries(lambda p: add_r2(p, variant="full", series_elastic=False))
        path = write("full", "urdf", self.dir)
        parsed = _geometries(lambda p: Parser(p).AddModels(str(path)))
        self.assertEqual(sorted(parsed[Role.kProximity]), sorted(built[Role.kProximity]))
        self._compare(built[Role.kProximity], parsed[Role.kProximity])
        self.assertEqual(parsed["contact"], built["contact"])
        visuals, parsed_visuals = built[Role.kIllustration], parsed[Role.kIllustration]
        capsules = [n for n, (_, shape, _, _) in visuals.items() if shape == "Capsule"]
        self.assertGreater(len(capsules), 50)
        self._compare(visuals, parsed_visuals, [n for n in visuals if n not in capsules])
        self.assertEqual(len(parsed_visuals), len(visuals) + 2 * len(capsules))
        for name in capsules:
            body, _, X, (radius, length) = visuals[name]
            self.assertEqual(parsed_visuals[name][:2], (body, "Cylinder"))
            np.testing.assert_allclose(parsed_visuals[name][2], X, rtol=0, atol=TOL)
            np.testing.assert_allclose(parsed_visuals[name][3], [radius, length], atol=TOL)
            for end, z in (("end0", -length / 2), ("end1", length / 2)):
                _, shape, X_end, size = parsed_visuals[f"{name}/{end}"]
                self.assertEqual((shape, size), ("Sphere", [radius]))
                np.testing.assert_allclose(X_end[:3, 3], X[:3, 3] + z * X[:3, 2], atol=TOL)


class YourdfpyReadsTheExportTest(ExportCase):
    """An independent URDF parser sees the builder's joints, limits, mass and frames."""

    def test_legs_and_full(self):
        for variant in ("legs", "full"):
            with self.subTest(variant=variant):
                self._check(variant)

    def _check(self, variant):
        robot = yourdfpy.URDF.load(str(write(variant, "urdf", self.dir)), load_meshes=False)
        built, context = _builder(variant)
        built_joints = _joints(built)
        del built_joints[BUILDER_WELD]
        joints = {j.name: j for j in robot.robot.joints}
        self.assertEqual(joints.pop(WORLD_JOINT).parent, "world")
        self.assertEqual(sorted(joints), sorted(built_joints))
        actuated = {built.get_joint_actuator(i).joint().name()
                    for i in built.GetJointActuatorIndices()}
        for name, joint in joints.items():
            built_joint = built_joints[name]
            self.assertEqual(joint.type, "fixed" if built_joint.num_positions() == 0
                             else "revolute", name)
            if joint.type == "revolute":
                np.testing.assert_allclose(
                    [joint.limit.lower, joint.limit.upper],
                    [built_joint.position_lower_limits()[0],
                     built_joint.position_upper_limits()[0]], rtol=0, atol=TOL)
                # A coupled joint is the builder's unactuated revolute joint.
                self.assertEqual(joint.mimic is None, name in actuated, name)
        mimics = [j for j in joints.values() if j.mimic is not None]
        self.assertEqual(len(mimics), len(built.GetConstraintIds()))
        self.assertTrue(all(j.mimic.multiplier == 1.0 and j.mimic.offset == 0.0 for j in mimics))
        bodies = _bodies(built)
        self.assertEqual(sorted(link.name for link in robot.robot.links),
                         sorted([*bodies, "world"]))
        self.assertAlmostEqual(
            sum(link.inertial.mass for link in robot.robot.links if link.inertial),
            sum(b.get_mass(context) for b in bodies.values()), delta=TOL)
        robot.update_cfg(np.zeros(len(robot.actuated_joint_names)))
        for name in KEY_FRAMES[variant] + sorted(bodies):
            np.testing.assert_allclose(
                robot.get_transform(name, "world"),
                built.EvalBodyPoseInWorld(context, bodies[name]).GetAsMatrix4(),
                rtol=0, atol=TOL, err_msg=name)


class FloatingTest(ExportCase):
    def test_floating_is_the_builders_free_robot(self):
        """No world link: Drake gives r2/robot_world a free joint, as add_r2(base_frame=None);
        the links sit where the builder puts them relative to r2/robot_world."""
        for fmt in ("urdf", "sdf"):
            with self.subTest(fmt=fmt):
                path = write("legs", fmt, self.dir, floating=True)
                built, built_context = _finalized(lambda p: add_r2(
                    p, variant="legs", series_elastic=False, base_frame=None))
                parsed, parsed_context = _parsed(path)
                self.assertEqual(parsed.num_positions(), built.num_positions())
                self.assertEqual(parsed.GetFloatingBaseBodies(), {parsed.GetBodyByName(
                    "r2/robot_world").index()})
                built_bodies, parsed_bodies = _bodies(built), _bodies(parsed)
                for name, body in built_bodies.items():
                    frame = built.GetFrameByName("r2/robot_world")
                    X_built = built.CalcRelativeTransform(built_context, frame, body.body_frame())
                    X_parsed = parsed.CalcRelativeTransform(
                        parsed_context, parsed.GetFrameByName("r2/robot_world"),
                        parsed_bodies[name].body_frame())
                    np.testing.assert_allclose(X_parsed.GetAsMatrix4(), X_built.GetAsMatrix4(),
                                               rtol=0, atol=TOL, err_msg=name)
        robot = yourdfpy.URDF.load(str(write("legs", "urdf", self.dir, floating=True)),
                                   load_meshes=False)
        self.assertEqual(robot.base_link, "r2/robot_world")


class SeriesElasticFiguresTest(ExportCase):
    def test_a_comment_before_each_series_elastic_joint(self):
        groups = load_actuation()
        for variant, fmt in (("legs", "urdf"), ("full", "urdf"), ("full", "sdf")):
            with self.subTest(variant=variant, fmt=fmt):
                parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
                root = ET.parse(write(variant, fmt, self.dir), parser).getroot()
                parent = root if fmt == "urdf" else root.find("model")
                items = list(parent)
                noted = []
                for comment, joint in zip(items, items[1:], strict=False):
                    if comment.tag is ET.Comment and "series-elastic" in comment.text:
                        self.assertEqual(joint.tag, "joint")
                        name = joint.get("name")
                        group = groups.group_of(name)
                        self.assertIn(f"{name}/spring (spring_stiffness "
                                      f"{group.spring_stiffness} N m/rad", comment.text)
                        noted.append(name)
                se = [n for n in noted if groups.group_of(n).series_elastic]
                self.assertEqual(len(se), len(noted))
                self.assertEqual(len(noted), SERIES_ELASTIC_JOINTS[variant])


class McapFramesTest(ExportCase):
    def test_logged_frames_are_the_urdf_links_plus_flanges(self):
        """The log's /transforms child frames are the URDF's links (Foxglove matches them by
        name), plus the series-elastic flanges that the URDF's single joints do not have."""
        builder = DiagramBuilder()
        plant = builder.AddSystem(MultibodyPlant(TIME_STEP))
        add_r2(plant, variant="legs", series_elastic=True)
        plant.Finalize()
        path = self.dir / "frames.mcap"
        with McapRunLog(path) as log:
            logger = builder.AddSystem(McapLogger(log))
            builder.Connect(plant.get_body_poses_output_port(),
                            logger.add_transforms_topic(plant))
            Simulator(builder.Build()).AdvanceTo(0.0)
        (message,) = read_messages(path).topic("/transforms")
        frames = {t["child_frame_id"] for t in message.data["transforms"]}
        links = {link.name for link in yourdfpy.URDF.load(
            str(write("legs", "urdf", self.dir)), load_meshes=False).robot.links} - {"world"}
        self.assertEqual({t["parent_frame_id"] for t in message.data["transforms"]}, {"world"})
        self.assertEqual(len(frames - links), SERIES_ELASTIC_JOINTS["legs"])
        self.assertTrue(all(f.endswith("/flange") for f in frames - links), frames - links)
        self.assertEqual(links - frames, set())


class CommandTest(ExportCase):
    def test_writes_the_file_and_rejects_an_unknown_format(self):
        with contextlib.redirect_stdout(io.StringIO()) as out:
            status = main(["export", "--variant", "legs", "--format", "sdf",
                           "--out", str(self.dir / "out")])
        self.assertEqual(status, 0)
        path = self.dir / "out" / "r2_legs.sdf"
        self.assertEqual(out.getvalue(), f"wrote {path}\n")
        self.assertEqual(ET.parse(path).getroot().find("model").get("name"), "r2")
        with self.assertRaises(SystemExit), contextlib.redirect_stderr(io.StringIO()) as err:
            main(["export", "--format", "mjcf", "--out", str(self.dir)])
        self.assertIn("invalid choice: 'mjcf'", err.getvalue())
