"""InverseDynamics on R2's rigid models, cross-checked against Drake's own algorithms run here
on independently built plants (per-joint Joint APIs, not the system's index maps)."""

import dataclasses
import unittest

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from r2_drake.model import add_r2
from r2_drake.robodyn.dynamics.desired_dynamics import DesiredDynamics
from r2_drake.robodyn.dynamics.gravity_scale import GravityScale, limb_of_joint
from r2_drake.robodyn.dynamics.inverse_dynamics import InverseDynamics, InverseDynamicsParams
from r2_drake.robodyn.rigid_models import R2_BASES, build_r2_rigid_models

RTOL = 1e-9  # relative to the largest entry of the reference vector
G_STANCHION = np.array([0.0, 0.0, 9.81])  # m/s^2 in r2/robot_base, R2 upright


def reference_plant(variant, base, gravity, X_WB=None):
    plant = MultibodyPlant(0.0)
    add_r2(plant, variant=variant, series_elastic=False, base_frame=base,
           X_WB=RigidTransform() if X_WB is None else X_WB)
    if gravity is not None:
        plant.mutable_gravity_field().set_gravity_vector(gravity)
    plant.Finalize()
    return plant


def held(q, v, a, period=InverseDynamicsParams.period):
    """The command (q, v, a) at the middle of its hold: q + v T/2 + a T^2/8, v + a T/2."""
    lead = 0.5 * period
    return q + lead * v + 0.5 * lead * lead * a, v + lead * a


def reference(plant, names, series_elastic, q, v, a):
    """Drake's inverse dynamics, gravity forces and mass matrix by joint name, at the middle
    of the hold of the command (q, v, a) (`held`); joints without springs at zero v and a.
    Returns the series-elastic rows (and, for the mass matrix, the series-elastic block)."""
    q, v = held(q, v, a)
    context = plant.CreateDefaultContext()
    vdot = np.zeros(plant.num_velocities())
    for name, qi, vi, ai in zip(names, q, v, a, strict=True):
        joint = plant.GetJointByName(name)
        joint.set_angle(context, qi)
        if name in series_elastic:
            joint.set_angular_rate(context, vi)
            vdot[joint.velocity_start()] = ai
    rows = [plant.GetJointByName(n).velocity_start() for n in series_elastic]
    feedforward = plant.CalcInverseDynamics(context, vdot, MultibodyForces(plant))[rows]
    gravity = -plant.CalcGravityGeneralizedForces(context)[rows]
    mass = plant.CalcMassMatrix(context)[np.ix_(rows, rows)]
    return feedforward, gravity, mass


def assert_close(test, actual, expected, what):
    np.testing.assert_allclose(actual, expected, rtol=RTOL,
                               atol=RTOL * max(1.0, np.max(np.abs(expected))), err_msg=what)


class InverseDynamicsCase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.models = {v: build_r2_rigid_models(v) for v in ("legs", "full")}

    def make(self, variant="legs", **params):
        system = InverseDynamics(self.models[variant], InverseDynamicsParams(**params))
        simulator = Simulator(system)
        return system, simulator, simulator.get_mutable_context()

    def fix(self, system, context, q, v, a, scale):
        system.get_desired_state_input_port().FixValue(context, np.concatenate([q, v]))
        system.get_desired_acceleration_input_port().FixValue(context, a)
        system.get_gravity_scale_input_port().FixValue(context, scale)

    def outputs(self, system, context):
        return np.vstack([system.get_feedforward_torque_output_port().Eval(context),
                          system.get_gravity_torque_output_port().Eval(context),
                          system.get_effective_inertia_output_port().Eval(context)])

    def random_command(self, rng, n):
        return rng.uniform(-1.5, 1.5, n), rng.uniform(-1.0, 1.0, n), rng.uniform(-2.0, 2.0, n)


class TestPortsAndOrder(InverseDynamicsCase):
    def test_ports_and_order_come_from_the_model(self):
        system, _, _ = self.make("legs")
        names, se = system.joint_names(), system.series_elastic_joint_names()
        self.assertEqual(len(names), 20)  # 14 leg joints, 3 gripper joints per leg
        self.assertEqual(se, tuple(f"r2/{s}_leg/joint{i}" for s in ("left", "right")
                                   for i in range(7)))
        self.assertEqual(system.bases(), R2_BASES)
        sizes = {"desired_state": 40, "desired_acceleration": 20, "gravity_scale": 14, "base": 1,
                 "contact_wrench": 6}
        for name, size in sizes.items():
            self.assertEqual(system.GetInputPort(name).size(), size, name)
        for name in ("feedforward_torque", "gravity_torque", "effective_inertia"):
            self.assertEqual(system.GetOutputPort(name).size(), 14, name)
        self.assertEqual(system.get_mass_matrix_output_port().size(), 14 * 14)
        self.assertEqual(system.get_base_status_output_port().size(), 3)
        full, _, _ = self.make("full")
        self.assertEqual(len(full.series_elastic_joint_names()), 25)  # waist, 2x5 arm, 2x7 leg


class TestAgainstDrake(InverseDynamicsCase):
    def test_random_states_at_each_base(self):
        rng = np.random.default_rng(11)
        for variant in ("legs", "full"):
            system, _, context = self.make(variant)
            names, se = system.joint_names(), system.series_elastic_joint_names()
            for base in R2_BASES:
                gravity = rng.normal(size=3)
                gravity *= 9.81 / np.linalg.norm(gravity)
                system.set_base(context, base, gravity)
                plant = reference_plant(variant, base, gravity)
                for _ in range(3):
                    q, v, a = self.random_command(rng, len(names))
                    scale = rng.uniform(0.0, 1.0, len(se))
                    self.fix(system, context, q, v, a, scale)
                    feedforward, gravity_torque, mass = reference(plant, names, se, q, v, a)
                    out = self.outputs(system, context)
                    block = system.get_mass_matrix_output_port().Eval(context)
                    with self.subTest(variant=variant, base=base):
                        assert_close(self, out[0], feedforward, "feedforward_torque")
                        assert_close(self, out[1], scale * gravity_torque, "gravity_torque")
                        assert_close(self, out[2], np.diag(mass), "effective_inertia")
                        assert_close(self, block, mass.reshape(-1), "mass_matrix")
                        self.assertGreater(np.max(np.abs(feedforward)), 1.0)

    def test_default_gravity_is_the_stanchion_upright(self):
        # Reference: R2 welded upright as add_r2 does by default, Drake's default gravity.
        rng = np.random.default_rng(12)
        system, _, context = self.make("legs")
        names, se = system.joint_names(), system.series_elastic_joint_names()
        plant = reference_plant("legs", "r2/robot_base", None, X_WB=None)
        upright = MultibodyPlant(0.0)
        add_r2(upright, variant="legs", series_elastic=False)
        upright.Finalize()
        q, v, a = self.random_command(rng, len(names))
        self.fix(system, context, q, v, a, np.ones(len(se)))
        _, expected, _ = reference(upright, names, se, q, v, a)
        _, unrotated, _ = reference(plant, names, se, q, v, a)
        assert_close(self, self.outputs(system, context)[1], expected, "gravity_torque")
        self.assertGreater(np.max(np.abs(expected - unrotated)), 1.0)  # the pose matters

    def test_joints_without_springs_count_only_through_their_mass(self):
        rng = np.random.default_rng(13)
        system, _, context = self.make("full")
        names, se = system.joint_names(), system.series_elastic_joint_names()
        rigid = np.array([n not in se for n in names])
        q, v, a = self.random_command(rng, len(names))
        self.fix(system, context, q, v, a, np.ones(len(se)))
        before = self.outputs(system, context).copy()
        v2, a2 = v.copy(), a.copy()
        v2[rigid] += 3.0
        a2[rigid] -= 5.0
        self.fix(system, context, q, v2, a2, np.ones(len(se)))
        changed = self.outputs(system, context).copy()
        # They count only through where the hold's middle puts them: the same outputs as the
        # first command with the rigid joints moved there.
        q_moved = q + held(q, v2, a2)[0] - held(q, v, a)[0]
        self.fix(system, context, q_moved, v, a, np.ones(len(se)))
        assert_close(self, changed, self.outputs(system, context), "rigid joints' v, a")
        q2 = q.copy()
        q2[names.index("r2/left_arm/wrist/pitch")] += 0.5
        self.fix(system, context, q2, v, a, np.ones(len(se)))
        self.assertGreater(np.max(np.abs(self.outputs(system, context)[1] - before[1])), 1e-4)


class TestReversedJoints(InverseDynamicsCase):
    def test_a_joint_coordinate_means_the_same_at_every_base(self):
        # The pose of one gripper seen from the other, and of a hand from the body, at the
        # same angles by name, whichever body is the root (Drake reverses the path to it).
        rng = np.random.default_rng(14)
        names = self.models["full"].joint_names()
        plants = [reference_plant("full", base, None) for base in R2_BASES]
        pairs = [("r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip"),
                 ("r2/robot_base", "r2/left_palm"), ("r2/right_leg/gripper/tip", "r2/head")]
        for _ in range(5):
            q = rng.uniform(-1.5, 1.5, len(names))
            poses = []
            for plant in plants:
                context = plant.CreateDefaultContext()
                for name, qi in zip(names, q, strict=True):
                    plant.GetJointByName(name).set_angle(context, qi)
                poses.append([plant.CalcRelativeTransform(
                    context, plant.GetFrameByName(a), plant.GetFrameByName(b)).GetAsMatrix34()
                    for a, b in pairs])
            for other in poses[1:]:
                np.testing.assert_allclose(other, poses[0], atol=1e-12)


class TestBaseSwitch(InverseDynamicsCase):
    RATE = 2.5  # 1/s: 20 ticks of 0.02 s

    def run_switch(self, system, simulator, context, commands, ticks):
        """Advance one tick per entry of `commands` (the base input); outputs per tick."""
        out = [self.outputs(system, context).copy()]
        for base in commands[:ticks]:
            system.get_base_input_port().FixValue(context, [base])
            simulator.AdvanceTo((round(context.get_time() / 0.02) + 1) * 0.02)
            out.append(self.outputs(system, context).copy())
        return np.array(out)

    def test_switch_is_a_crossfade_without_steps(self):
        rng = np.random.default_rng(15)
        system, simulator, context = self.make("legs", base_blend_rate=self.RATE)
        names, se = system.joint_names(), system.series_elastic_joint_names()
        q, v, a = self.random_command(rng, len(names))
        self.fix(system, context, q, v, a, np.ones(len(se)))
        system.get_base_input_port().FixValue(context, [0])
        simulator.Initialize()
        out = self.run_switch(system, simulator, context, [0] * 3 + [1] * 30, 33)
        old, new = out[0], out[-1]
        blend_step = self.RATE * 0.02 * np.abs(new - old)
        steps = np.abs(np.diff(out, axis=0))
        self.assertTrue(np.all(steps <= blend_step + 1e-9 * np.abs(new).max()),
                        "a torque command stepped by more than one blend step")
        np.testing.assert_array_equal(out[3], old)  # nothing moves before the switch
        self.assertGreater(np.max(np.abs(new - old)), 10.0)  # the models do differ
        np.testing.assert_array_equal(system.get_base_status_output_port().Eval(context),
                                      [1, 0, 1])
        # After the crossfade the outputs are the new base's model, gravity carried over.
        gravity = context.get_discrete_state_vector().get_value()[3:6]
        R = reference_plant("legs", "r2/robot_base", None)
        ctx = R.CreateDefaultContext()
        for name, qi in zip(names, held(q, v, a)[0], strict=True):
            R.GetJointByName(name).set_angle(ctx, qi)
        R_tip_base = R.CalcRelativeRotationMatrix(
            ctx, R.GetFrameByName("r2/left_leg/gripper/tip"), R.world_frame()).matrix()
        np.testing.assert_allclose(gravity, R_tip_base @ G_STANCHION, atol=1e-12)
        ff, grav, mass = reference(reference_plant("legs", R2_BASES[1], gravity),
                                   names, se, q, v, a)
        assert_close(self, new, np.vstack([ff, grav, np.diag(mass)]), "outputs at the new base")

    def test_gravity_on_the_reaching_leg_is_the_same_physical_load(self):
        # The right leg's outboard links are the same whether the root is the stanchion or
        # the left gripper, so with gravity carried over its gravity torques must agree.
        rng = np.random.default_rng(16)
        system, simulator, context = self.make("legs", base_blend_rate=50.0)
        names, se = system.joint_names(), system.series_elastic_joint_names()
        q, v, a = self.random_command(rng, len(names))
        self.fix(system, context, q, v, a, np.ones(len(se)))
        system.get_base_input_port().FixValue(context, [0])
        simulator.Initialize()
        at_stanchion = self.outputs(system, context)[1].copy()
        self.run_switch(system, simulator, context, [1, 1], 2)
        at_gripper = self.outputs(system, context)[1]
        right = [i for i, n in enumerate(se) if "right_leg" in n]
        assert_close(self, at_gripper[right], at_stanchion[right], "right leg gravity torque")
        left = [i for i, n in enumerate(se) if "left_leg" in n]
        self.assertGreater(np.max(np.abs(at_gripper[left] - at_stanchion[left])), 1.0)

    def test_reversal_mid_crossfade_and_third_base_waits(self):
        rng = np.random.default_rng(17)
        system, simulator, context = self.make("legs", base_blend_rate=self.RATE)
        names, se = system.joint_names(), system.series_elastic_joint_names()
        self.fix(system, context, *self.random_command(rng, len(names)), np.ones(len(se)))
        system.get_base_input_port().FixValue(context, [0])
        simulator.Initialize()
        old = self.outputs(system, context).copy()
        out = self.run_switch(system, simulator, context, [1] * 8 + [0] * 30, 38)
        mid = out[8]
        steps = np.abs(np.diff(out, axis=0))
        self.assertTrue(np.all(steps <= self.RATE * 0.02 * np.abs(mid - old) / 0.4 + 1e-9))
        np.testing.assert_allclose(out[-1], old, rtol=1e-12, atol=1e-12)
        # A third base asked for mid-crossfade is taken once the crossfade has ended.
        self.run_switch(system, simulator, context, [1] * 5 + [2] * 5, 10)
        status = system.get_base_status_output_port().Eval(context)
        np.testing.assert_allclose(status, [1, 0, 10 * 0.05], atol=1e-12)  # still base 1
        self.run_switch(system, simulator, context, [2] * 12, 12)
        np.testing.assert_allclose(system.get_base_status_output_port().Eval(context),
                                   [2, 1, 0.05 * 2], atol=1e-12)


class TestWiring(InverseDynamicsCase):
    def test_dynamics_components_in_one_diagram(self):
        # The intended wiring: GravityScale -> InverseDynamics -> DesiredDynamics, in one tick.
        builder = DiagramBuilder()
        models = self.models["legs"]
        n, se = len(models.joint_names()), models.series_elastic_joint_names()
        inverse = builder.AddSystem(InverseDynamics(models))
        desired = builder.AddSystem(DesiredDynamics(len(se)))
        scale = builder.AddSystem(GravityScale([limb_of_joint(j) for j in se]))
        source = {
            inverse.get_desired_state_input_port(): np.zeros(2 * n),
            inverse.get_desired_acceleration_input_port(): np.zeros(n),
            inverse.get_base_input_port(): [0.0],
            desired.get_desired_natural_frequency_input_port(): np.full(len(se), 20.0),
            desired.get_desired_damping_ratio_input_port(): np.full(len(se), 1.2),
            scale.get_desired_gravity_scale_input_port(): [1.0, 0.0],
        }
        for port, value in source.items():
            builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(),
                            port)
        builder.Connect(scale.get_gravity_scale_output_port(),
                        inverse.get_gravity_scale_input_port())
        builder.Connect(inverse.get_effective_inertia_output_port(),
                        desired.get_effective_inertia_input_port())
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.AdvanceTo(0.1)
        context = simulator.get_context()
        m = inverse.get_effective_inertia_output_port().Eval(
            inverse.GetMyContextFromRoot(context))
        k = desired.get_stiffness_output_port().Eval(desired.GetMyContextFromRoot(context))
        np.testing.assert_allclose(k, m * 400.0, rtol=1e-12)  # (1), no limit binds
        gravity = inverse.get_gravity_torque_output_port().Eval(
            inverse.GetMyContextFromRoot(context))
        self.assertTrue(np.all(gravity[7:] == 0.0))  # right leg uncompensated
        self.assertGreater(np.max(np.abs(gravity[:7])), 1.0)


class TestOffloadedGravity(InverseDynamicsCase):
    def test_gravity_root_holds_a_robot_offloaded_through_its_centre_of_mass(self):
        """Base gripper welded, weight carried upward through the centre of mass at the
        pelvis (ARGOS): the static torques are -(Q_gravity + J_attach^T F_argos), computed
        here on an independent plant rooted at the gripper."""
        base = "r2/left_leg/gripper/tip"
        system, _, context = self.make("legs", initial_base=base,
                                       gravity_root="r2/robot_base")
        rng = np.random.default_rng(11)
        names, se = system.joint_names(), system.series_elastic_joint_names()
        g_W = np.array([0.0, 0.0, -9.81])
        plant = reference_plant("legs", base, g_W)
        plant_context = plant.CreateDefaultContext()
        for _ in range(5):
            q = rng.uniform(-1.5, 1.5, len(names))
            for name, qi in zip(names, q, strict=True):
                plant.GetJointByName(name).set_angle(plant_context, qi)
            pelvis = plant.GetFrameByName("r2/robot_base")
            p_WC = plant.CalcCenterOfMassPositionInWorld(plant_context)
            p_PC = pelvis.CalcPoseInWorld(plant_context).inverse() @ p_WC
            J = plant.CalcJacobianTranslationalVelocity(
                plant_context, JacobianWrtVariable.kV, pelvis, p_PC, plant.world_frame(),
                plant.world_frame())
            argos = -plant.CalcTotalMass(plant_context) * g_W
            static = -(plant.CalcGravityGeneralizedForces(plant_context) + J.T @ argos)
            rows = [plant.GetJointByName(n).velocity_start() for n in se]
            system.set_base(context, base, g_W)  # the base frame is the world here
            self.fix(system, context, q, np.zeros(len(names)), np.zeros(len(names)),
                     np.ones(len(se)))
            assert_close(self, system.get_gravity_torque_output_port().Eval(context),
                         static[rows], "offloaded gravity torque")

    def test_unknown_gravity_root(self):
        with self.assertRaisesRegex(ValueError, r"gravity_root = 'r2/head'"):
            self.make("legs", gravity_root="r2/head")


class TestRefusals(InverseDynamicsCase):
    def test_bad_parameters(self):
        cases = {"period": dict(period=0.0), "base_blend_rate": dict(base_blend_rate=-1.0),
                 "initial_base": dict(initial_base="r2/head"),
                 "gravity_in_initial_base": dict(gravity_in_initial_base=[0.0, float("nan"), 1.0])}
        for field, change in cases.items():
            params = dataclasses.replace(InverseDynamicsParams(), **change)
            with self.subTest(field=field), self.assertRaisesRegex(ValueError, field):
                InverseDynamics(self.models["legs"], params)
        with self.assertRaisesRegex(ValueError, "gravity_in_initial_base.*3 entries"):
            InverseDynamics(self.models["legs"],
                            InverseDynamicsParams(gravity_in_initial_base=[0.0, 9.81]))

    def test_bad_base_input(self):
        system, simulator, context = self.make("legs")
        n, n_se = len(system.joint_names()), len(system.series_elastic_joint_names())
        self.fix(system, context, np.zeros(n), np.zeros(n), np.zeros(n), np.ones(n_se))
        for bad in (3.0, 0.5, -1.0):
            system.get_base_input_port().FixValue(context, [bad])
            with self.subTest(base=bad), self.assertRaisesRegex(ValueError, "base"):
                simulator.AdvanceTo((round(context.get_time() / 0.02) + 1) * 0.02)


if __name__ == "__main__":
    unittest.main()
