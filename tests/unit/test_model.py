"""The R2 MultibodyPlant: structure, transcription, series-elastic physics, bases, grasps."""

import unittest

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    DiscreteContactApproximation,
    MultibodyPlant,
)
from pydrake.multibody.tree import ForceElementIndex, RevoluteSpring, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.model import add_r2, set_link_angles
from r2_drake.model.actuation import load_actuation
from r2_drake.model.grasp import add_grasp_welds
from r2_drake.model.gravity import set_gravity_mode
from r2_drake.model.posture import link_angles, series_elastic_joint_names, source_joint_names
from r2_drake.model.world import WorldConfig, add_world
from r2_drake.plant.argos_offload import ArgosOffload, add_argos_offload

TIME_STEP = 2e-4  # s, the 5 kHz plant step

# Zero-angle positions in r2/robot_base (m), from the parameter sheet's notes.
ZERO_ANGLE_TIPS = {
    "r2/left_leg/gripper/tip": (-0.0055, -0.2466, 1.3611),
    "r2/right_leg/gripper/tip": (0.0025, 0.2481, 1.3611),
    "r2/left_palm": (0.2126, -0.9899, -0.5443),
    "r2/right_palm": (0.2126, 0.9899, -0.5443),
    "r2/head": (0.0610, -0.0075, -0.7920),
}
SHEET_TOTAL_MASS = 215.48  # kg, the sheet's sum over all links


def _plant(variant="full", series_elastic=True, base_frame="r2/robot_base", time_step=TIME_STEP,
           **kwargs):
    plant = MultibodyPlant(time_step)
    instance = add_r2(plant, variant=variant, series_elastic=series_elastic,
                      base_frame=base_frame, **kwargs)
    plant.Finalize()
    return plant, instance


class TestStructure(unittest.TestCase):
    # Source revolute joints: waist 1, neck 3, arms 2x7, hands 2x18, legs 2x7, grippers 2x3.
    # Coupled (unactuated) joints: 6 per hand, 2 per gripper. Series-elastic: 25.
    EXPECTED = {
        # variant: (source revolute joints, coupled joints, series-elastic joints)
        "full": (74, 16, 25),
        "no_hands": (74 - 36, 4, 25),
        "legs": (14 + 6, 4, 14),
    }

    def test_counts_per_variant(self):
        for variant, (revolute, coupled, elastic) in self.EXPECTED.items():
            for series_elastic in (True, False):
                with self.subTest(variant=variant, series_elastic=series_elastic):
                    plant, instance = _plant(variant, series_elastic)
                    elements = [plant.get_force_element(ForceElementIndex(i))
                                for i in range(plant.num_force_elements())]
                    springs = [e for e in elements if isinstance(e, RevoluteSpring)]
                    n_elastic = elastic if series_elastic else 0
                    self.assertEqual(len(source_joint_names(plant, instance)), revolute)
                    self.assertEqual(plant.num_positions(), revolute + n_elastic)
                    self.assertEqual(plant.num_actuators(), revolute - coupled)
                    self.assertEqual(len(springs), n_elastic)
                    self.assertEqual(len(series_elastic_joint_names(plant, instance)), n_elastic)
                    self.assertEqual(len(plant.GetConstraintIds()), coupled)

    def test_series_elastic_joints_are_the_papers(self):
        plant, instance = _plant("full")
        names = set(series_elastic_joint_names(plant, instance))
        expected = {f"r2/{side}_leg/joint{i}" for side in ("left", "right") for i in range(7)}
        expected |= {f"r2/{side}_arm/joint{i}" for side in ("left", "right") for i in range(5)}
        expected |= {"r2/waist/joint0"}
        self.assertEqual(names, expected)

    def test_total_mass_matches_sheet(self):
        plant, instance = _plant("full")
        context = plant.CreateDefaultContext()
        mass = sum(plant.get_body(i).get_mass(context) for i in plant.GetBodyIndices(instance))
        self.assertAlmostEqual(mass / SHEET_TOTAL_MASS, 1.0, delta=1e-3)

    def test_zero_angle_tip_positions(self):
        for series_elastic in (True, False):
            plant, _ = _plant("full", series_elastic, X_WB=RigidTransform())
            context = plant.CreateDefaultContext()
            set_link_angles(plant, context, dict.fromkeys(source_joint_names(plant), 0.0),
                            within_limits=False)
            base = plant.GetFrameByName("r2/robot_base")
            for frame, expected in ZERO_ANGLE_TIPS.items():
                with self.subTest(frame=frame, series_elastic=series_elastic):
                    p = plant.GetFrameByName(frame).CalcPose(context, base).translation()
                    np.testing.assert_allclose(p, expected, atol=1e-4)

    def test_default_posture_within_joint_limits(self):
        """Zero, or the nearest limit where zero is outside the range (arm joint2)."""
        plant, _ = _plant("full", False)
        context = plant.CreateDefaultContext()
        angles = link_angles(plant, context)
        for name, angle in angles.items():
            joint = plant.GetJointByName(name)
            lower, upper = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
            with self.subTest(joint=name):
                self.assertEqual(angle, min(max(0.0, lower), upper))
        self.assertEqual(angles["r2/left_arm/joint2"], -0.3318)

    def test_all_inertias_physically_valid(self):
        plant, instance = _plant("full")
        context = plant.CreateDefaultContext()
        for i in plant.GetBodyIndices(instance):
            body = plant.get_body(i)
            with self.subTest(body=body.name()):
                inertia = body.CalcSpatialInertiaInBodyFrame(context)
                self.assertTrue(inertia.IsPhysicallyValid())


class TestSeriesElasticPhysics(unittest.TestCase):
    JOINT = "r2/left_leg/joint3"

    def test_static_deflection_is_torque_over_stiffness(self):
        """Link held by a weld to the world; a motor torque tau deflects the spring by tau/k."""
        tau = 120.0  # N m, joint side
        k = load_actuation().group_of(self.JOINT).spring_stiffness
        reference, _ = _plant("legs")
        reference_context = reference.CreateDefaultContext()
        X_WK = RigidTransform(
            reference.GetBodyByName("r2/left_knee").EvalPoseInWorld(reference_context)
        )
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
        instance = add_r2(plant, variant="legs")
        set_gravity_mode(plant, "zero")
        # Drake 1.51.1 crashes on a weld constraint to the world body itself: use an anchor.
        anchor = plant.AddRigidBody(
            "anchor", instance, SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1)
        )
        plant.WeldFrames(plant.world_frame(), anchor.body_frame())
        plant.AddWeldConstraint(
            plant.GetBodyByName("r2/left_knee", instance), RigidTransform(), anchor, X_WK
        )
        plant.Finalize()
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyContextFromRoot(context)
        u = np.zeros(plant.num_actuators())
        actuator = plant.GetJointActuatorByName(self.JOINT, instance)
        u[int(actuator.input_start())] = tau
        plant.get_actuation_input_port().FixValue(plant_context, u)
        # Extra motor damping settles the motor-spring mode fast; it does not change statics.
        plant.GetJointByName(self.JOINT + "/motor").SetDamping(plant_context, 50.0)
        Simulator(diagram, context).AdvanceTo(1.0)
        motor = plant.GetJointByName(self.JOINT + "/motor").get_angle(plant_context)
        spring = plant.GetJointByName(self.JOINT + "/spring").get_angle(plant_context)
        self.assertAlmostEqual(motor, tau / k, delta=0.01 * tau / k)
        self.assertAlmostEqual(motor + spring, 0.0, delta=1e-3 * tau / k)

    def test_reflected_inertia_on_motor_coordinate(self):
        plant, instance = _plant("legs")
        context = plant.CreateDefaultContext()
        group = load_actuation().group_of(self.JOINT)
        actuator = plant.GetJointActuatorByName(self.JOINT, instance)
        index = plant.GetJointByName(self.JOINT + "/motor").velocity_start()
        with_rotor = plant.CalcMassMatrix(context)
        actuator.SetRotorInertia(context, 0.0)
        without_rotor = plant.CalcMassMatrix(context)
        difference = with_rotor - without_rotor
        expected = group.rotor_inertia * group.gear_ratio**2
        self.assertAlmostEqual(difference[index, index], expected, delta=1e-12 * expected)
        difference[index, index] = 0.0
        self.assertLess(np.abs(difference).max(), 1e-12)

    def test_rigid_model_link_side_matches_series_elastic(self):
        """Same link angles give the same link poses on both models."""
        elastic, _ = _plant("no_hands", True)
        rigid, _ = _plant("no_hands", False)
        rng = np.random.default_rng(3)
        angles = {n: rng.uniform(-1.0, 1.0) for n in source_joint_names(rigid)}
        contexts = [elastic.CreateDefaultContext(), rigid.CreateDefaultContext()]
        for plant, context in zip((elastic, rigid), contexts, strict=True):
            set_link_angles(plant, context, angles, within_limits=False)
            got = link_angles(plant, context)
            self.assertEqual(set(got), set(angles))
            for name, value in angles.items():
                self.assertAlmostEqual(got[name], value, delta=1e-12)
        for frame in ZERO_ANGLE_TIPS:
            X = [p.GetFrameByName(frame).CalcPoseInWorld(c)
                 for p, c in zip((elastic, rigid), contexts, strict=True)]
            np.testing.assert_allclose(X[0].GetAsMatrix4(), X[1].GetAsMatrix4(), atol=1e-12)


class TestBases(unittest.TestCase):
    def test_rooting_at_gripper_tip_keeps_link_kinematics(self):
        rng = np.random.default_rng(7)
        stanchion, _ = _plant("full", False, "r2/robot_base", time_step=0.0)
        angles = {n: rng.uniform(-1.0, 1.0) for n in source_joint_names(stanchion)}
        for base in ("r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip"):
            rooted, _ = _plant("full", False, base, time_step=0.0)
            self.assertEqual(source_joint_names(rooted), source_joint_names(stanchion))
            poses = []
            for plant in (stanchion, rooted):
                context = plant.CreateDefaultContext()
                set_link_angles(plant, context, angles, within_limits=False)
                reference = plant.GetFrameByName("r2/pelvis")
                poses.append([
                    plant.GetFrameByName(f).CalcPose(context, reference).GetAsMatrix4()
                    for f in ZERO_ANGLE_TIPS
                ])
            with self.subTest(base=base):
                np.testing.assert_allclose(poses[0], poses[1], atol=1e-12)

    def test_floating_robot_has_a_free_body(self):
        plant, _ = _plant("legs", base_frame=None)
        self.assertEqual(plant.num_positions(), 34 + 7)


class TestGraspAndOffload(unittest.TestCase):
    GRIPPER = "r2/left_leg/gripper/tip"

    def _floating_on_handrail(self, *, offload: bool):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
        world = add_world(plant, WorldConfig(seat_track=[], panel_size=[]))
        instance = add_r2(plant, variant="legs", base_frame=None)
        welds = add_grasp_welds(plant, instance, world.grasp_targets)
        plant.Finalize()
        if offload:
            add_argos_offload(builder, plant, instance)
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyContextFromRoot(context)
        plant.get_actuation_input_port().FixValue(plant_context, np.zeros(plant.num_actuators()))
        welds.release_all(plant, plant_context)
        grasp = plant.GetFrameByName("grasp", plant.GetModelInstanceByName("handrail_0::handrail"))
        X_WG = grasp.CalcPoseInWorld(plant_context)
        tip = plant.GetBodyByName(self.GRIPPER, instance)
        root = plant.GetBodyByName("r2/robot_world", instance)
        plant.SetFreeBodyPose(plant_context, root,
                              X_WG @ root.body_frame().CalcPose(plant_context, tip.body_frame()))
        welds.set_grasp(plant, plant_context, self.GRIPPER, "handrail_0")
        self.assertEqual(welds.held(plant, plant_context)[self.GRIPPER], "handrail_0")

        def tip_error():
            return np.linalg.norm(tip.EvalPoseInWorld(plant_context).translation()
                                  - X_WG.translation())

        return Simulator(diagram, context), plant, plant_context, welds, tip_error

    def test_weld_holds_offloaded_robot(self):
        simulator, *_, tip_error = self._floating_on_handrail(offload=True)
        simulator.AdvanceTo(0.5)
        self.assertLess(tip_error(), 1e-3)

    def test_weld_holds_full_weight_and_releases(self):
        simulator, plant, plant_context, welds, tip_error = self._floating_on_handrail(
            offload=False)
        simulator.AdvanceTo(0.3)
        self.assertLess(tip_error(), 1e-3)  # 725 N of weight on the weld
        welds.set_grasp(plant, plant_context, self.GRIPPER, None)
        self.assertIsNone(welds.held(plant, plant_context)[self.GRIPPER])
        simulator.AdvanceTo(0.6)
        self.assertGreater(tip_error(), 0.2)  # free fall: about 0.44 m in 0.3 s

    def test_offload_is_the_weight_through_the_centre_of_mass(self):
        plant, instance = _plant("legs", base_frame=None)
        argos = ArgosOffload(plant, instance)
        self.assertEqual(argos.get_state_input_port().get_name(), "state")
        self.assertEqual(argos.get_spatial_forces_output_port().get_name(), "spatial_forces")
        plant_context = plant.CreateDefaultContext()
        mass = plant.CalcTotalMass(plant_context)
        self.assertAlmostEqual(argos.offload_force_n, mass * 9.81, delta=1e-9)
        rng = np.random.default_rng(5)
        set_link_angles(plant, plant_context,
                        {n: rng.uniform(-1, 1) for n in source_joint_names(plant)},
                        within_limits=False)
        context = argos.CreateDefaultContext()
        argos.get_state_input_port().FixValue(
            context, plant.GetPositionsAndVelocities(plant_context))
        Simulator(argos, context).Initialize()  # the initialization event samples the COM
        (force,) = argos.get_spatial_forces_output_port().Eval(context)
        X_WB = plant.get_body(force.body_index).EvalPoseInWorld(plant_context)
        p_WCom = plant.CalcCenterOfMassPositionInWorld(plant_context, [instance])
        np.testing.assert_allclose(X_WB @ force.p_BoBq_B, p_WCom, atol=1e-12)
        np.testing.assert_allclose(force.F_Bq_W.translational(), [0, 0, mass * 9.81],
                                   rtol=1e-12)


class TestCouplers(unittest.TestCase):
    def test_gripper_jaws_move_together(self):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
        instance = add_r2(plant, variant="legs")
        set_gravity_mode(plant, "zero")
        plant.Finalize()
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyContextFromRoot(context)
        u = np.zeros(plant.num_actuators())
        jaw = plant.GetJointActuatorByName("r2/left_leg/gripper/jawLeft", instance)
        u[int(jaw.input_start())] = 0.5  # N m, closing
        plant.get_actuation_input_port().FixValue(plant_context, u)
        Simulator(diagram, context).AdvanceTo(0.2)
        angle = {n: plant.GetJointByName(f"r2/left_leg/gripper/{n}").get_angle(plant_context)
                 for n in ("jawLeft", "jawRight", "joint0")}
        self.assertGreater(angle["jawLeft"], 0.01)  # about 0.025 rad against the jaw damping
        self.assertAlmostEqual(angle["jawRight"], angle["jawLeft"], delta=1e-3)
        self.assertAlmostEqual(angle["joint0"], angle["jawLeft"], delta=1e-3)


class TestBadInput(unittest.TestCase):
    def test_unknown_variant(self):
        with self.assertRaisesRegex(ValueError, r"variant 'arms'.*full.*no_hands.*legs"):
            add_r2(MultibodyPlant(0.0), variant="arms")

    def test_unknown_base_frame(self):
        with self.assertRaisesRegex(ValueError, r"base_frame 'r2/left_palm'.*variant 'legs'"):
            add_r2(MultibodyPlant(0.0), variant="legs", base_frame="r2/left_palm")

    def test_unknown_joint_and_non_finite_angle(self):
        plant, _ = _plant("legs")
        context = plant.CreateDefaultContext()
        with self.assertRaisesRegex(ValueError, r"joint 'r2/waist/joint0'.*allowed.*left_leg"):
            set_link_angles(plant, context, {"r2/waist/joint0": 0.1})
        with self.assertRaisesRegex(ValueError, r"angle of joint 'r2/left_leg/joint1' is nan"):
            set_link_angles(plant, context, {"r2/left_leg/joint1": float("nan")})
        with self.assertRaisesRegex(ValueError, r"joint 'r2/left_leg/joint1/motor'"):
            set_link_angles(plant, context, {"r2/left_leg/joint1/motor": 0.1})

    def test_unknown_gravity_mode(self):
        with self.assertRaisesRegex(ValueError, r"gravity mode 'moon'.*earth.*zero.*argos"):
            set_gravity_mode(MultibodyPlant(0.0), "moon")


if __name__ == "__main__":
    unittest.main()
