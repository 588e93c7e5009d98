"""InverseDynamics' contact wrench (the force the robot exerts at a frame, fed forward
through the Jacobian) against Drake's own inverse dynamics with the reaction applied as an
external force, and the command that sets it."""

import unittest

import numpy as np
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.tree import MultibodyForces

from r2_drake.robodyn.dynamics.dynamics_commands import (
    DynamicsCommand,
    DynamicsCommands,
    SetContactWrench,
)
from r2_drake.robodyn.dynamics.inverse_dynamics import InverseDynamics, InverseDynamicsParams
from r2_drake.robodyn.rigid_models import R2_BASES
from tests.unit.test_robodyn_inverse_dynamics import (
    G_STANCHION,
    InverseDynamicsCase,
    assert_close,
    held,
    reference_plant,
)


class TestContactWrench(InverseDynamicsCase):
    """The contact wrench W_c the robot exerts at `contact_frame` (in that frame) adds J_c^T W_c
    to the feedforward. Reference: Drake's inverse dynamics with the environment's reaction
    -W_c applied to the frame's body as an external force (MultibodyForces), not a Jacobian."""

    FRAME = "r2/left_leg/gripper/tip"

    def test_against_drake_with_the_reaction_applied(self):
        rng = np.random.default_rng(21)
        system, _, context = self.make("legs", contact_frame=self.FRAME)
        names, se = system.joint_names(), system.series_elastic_joint_names()
        left = [i for i, n in enumerate(se) if n.startswith("r2/left_leg/")]
        for base in R2_BASES:
            system.set_base(context, base, G_STANCHION)
            plant = reference_plant("legs", base, G_STANCHION)
            ref_context = plant.CreateDefaultContext()
            frame = plant.GetFrameByName(self.FRAME)
            rows = [plant.GetJointByName(n).velocity_start() for n in se]
            q, v, a = self.random_command(rng, len(names))
            wrench = rng.normal(size=6) * [2.0, 2.0, 2.0, 20.0, 20.0, 20.0]
            self.fix(system, context, q, v, a, np.ones(len(se)))
            system.get_contact_wrench_input_port().FixValue(context, np.zeros(6))
            free = self.outputs(system, context)[0]
            system.get_contact_wrench_input_port().FixValue(context, wrench)
            pressed = self.outputs(system, context)[0]
            q, v = held(q, v, a)  # the feedforward is evaluated at the middle of its hold
            for name, qi, vi in zip(names, q, v, strict=True):
                joint = plant.GetJointByName(name)
                joint.set_angle(ref_context, qi)
                if name in se:
                    joint.set_angular_rate(ref_context, vi)
            vdot = np.zeros(plant.num_velocities())
            for name, ai in zip(names, a, strict=True):
                if name in se:
                    vdot[plant.GetJointByName(name).velocity_start()] = ai
            forces = MultibodyForces(plant)
            X_BC = frame.GetFixedPoseInBodyFrame()
            R_BC = X_BC.rotation().matrix()
            reaction = SpatialForce(-R_BC @ wrench[:3], -R_BC @ wrench[3:])
            frame.body().AddInForce(ref_context, X_BC.translation(), reaction,
                                    frame.body().body_frame(), forces)
            expected = plant.CalcInverseDynamics(ref_context, vdot, forces)[rows]
            unloaded = plant.CalcInverseDynamics(ref_context, vdot, MultibodyForces(plant))[rows]
            with self.subTest(base=base):
                assert_close(self, pressed, expected, "feedforward_torque with contact wrench")
                assert_close(self, free, unloaded, "feedforward_torque without")
                change = np.abs(pressed - free)[left]
                if base == self.FRAME:  # the wrench acts on the welded base: no joint feels it
                    self.assertLess(change.max(), 1e-9)
                else:
                    self.assertGreater(change.max(), 1.0)

    def test_zero_or_unconnected_leaves_the_feedforward_bit_for_bit(self):
        rng = np.random.default_rng(22)
        plain, _, plain_context = self.make("legs")
        system, _, context = self.make("legs", contact_frame=self.FRAME)
        n, n_se = len(system.joint_names()), len(system.series_elastic_joint_names())
        q, v, a = self.random_command(rng, n)
        for s, c in ((plain, plain_context), (system, context)):
            self.fix(s, c, q, v, a, np.ones(n_se))
        reference_out = self.outputs(plain, plain_context)
        np.testing.assert_array_equal(self.outputs(system, context), reference_out)
        system.get_contact_wrench_input_port().FixValue(context, np.zeros(6))
        np.testing.assert_array_equal(self.outputs(system, context), reference_out)
        plain.get_contact_wrench_input_port().FixValue(plain_context, np.zeros(6))
        np.testing.assert_array_equal(self.outputs(plain, plain_context), reference_out)

    def test_refusals(self):
        with self.assertRaisesRegex(ValueError, "contact_frame.*r2/nope"):
            InverseDynamics(self.models["legs"], InverseDynamicsParams(contact_frame="r2/nope"))
        system, _, context = self.make("legs")
        n, n_se = len(system.joint_names()), len(system.series_elastic_joint_names())
        self.fix(system, context, np.zeros(n), np.zeros(n), np.zeros(n), np.ones(n_se))
        system.get_contact_wrench_input_port().FixValue(context, [0, 0, 0, 0, 0, 4.0])
        with self.assertRaisesRegex(ValueError, "no contact_frame"):
            system.get_feedforward_torque_output_port().Eval(context)
        framed, _, framed_context = self.make("legs", contact_frame=self.FRAME)
        self.fix(framed, framed_context, np.zeros(n), np.zeros(n), np.zeros(n), np.ones(n_se))
        framed.get_contact_wrench_input_port().FixValue(framed_context,
                                                        [0, 0, 0, 0, float("nan"), 4.0])
        with self.assertRaisesRegex(ValueError, "contact_wrench"):
            framed.get_feedforward_torque_output_port().Eval(framed_context)


class TestContactWrenchCommand(unittest.TestCase):
    def test_set_read_and_refused(self):
        """A wrench on the command input reads back at once; a refused one (wrong size, not
        finite) leaves the last one in place."""
        joints = [f"r2/left_leg/joint{i}" for i in range(7)]
        commands = DynamicsCommands(joints, R2_BASES, initial_base="r2/robot_base")
        context = commands.CreateDefaultContext()
        port = commands.get_output_port_named("desired_contact_wrench")
        np.testing.assert_array_equal(port.Eval(context), np.zeros(6))
        good = [0.0, 0.1, 0.0, 0.0, 0.0, 4.0]
        sent = [DynamicsCommand(1, SetContactWrench(good))]
        commands.get_command_input_port().FixValue(context, sent)
        np.testing.assert_array_equal(port.Eval(context), good)
        for k, bad in enumerate(([0.0, 0.0, 4.0], [0.0] * 5 + [float("inf")])):
            with self.subTest(bad=bad):
                with self.assertRaisesRegex(ValueError, "contact_wrench"):
                    commands.check(SetContactWrench(bad))
                sent.append(DynamicsCommand(2 + k, SetContactWrench(bad)))
                commands.get_command_input_port().FixValue(context, sent)
                np.testing.assert_array_equal(commands.contact_wrench(context), good)


if __name__ == "__main__":
    unittest.main()
