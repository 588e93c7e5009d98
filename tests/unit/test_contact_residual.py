"""ContactResidual: the spring torque minus the model's expected torque for the motion the
link made, at the RoboDyn ticks."""

import unittest

import numpy as np
from pydrake.systems.analysis import Simulator

from r2_drake.robodyn.dynamics.contact_residual import ContactResidual

T = 0.02  # s


class ContactResidualTest(unittest.TestCase):
    def setUp(self):
        self.system = ContactResidual(2, T)
        self.simulator = Simulator(self.system)
        self.context = self.simulator.get_mutable_context()
        s, c = self.system, self.context
        self.inputs = {"tau": np.array([5.0, -2.0]), "ff": np.array([1.0, 0.5]),
                       "g": np.array([3.0, -1.0]), "M": np.array([[0.8, 0.3], [0.3, 0.2]]),
                       "a": np.array([1.0, 0.0])}
        s.get_torque_measured_input_port().FixValue(c, self.inputs["tau"])
        s.get_feedforward_torque_input_port().FixValue(c, self.inputs["ff"])
        s.get_gravity_torque_input_port().FixValue(c, self.inputs["g"])
        s.get_mass_matrix_input_port().FixValue(c, self.inputs["M"].reshape(-1))
        s.get_acceleration_command_input_port().FixValue(c, self.inputs["a"])
        self.velocity = s.get_velocity_measured_input_port()
        self.velocity.FixValue(c, [0.5, 0.0])

    def residual(self):
        return self.system.get_residual_output_port().Eval(self.context)

    def test_zero_until_a_tick_has_held_the_signals(self):
        np.testing.assert_array_equal(self.residual(), [0.0, 0.0])

    def test_held_model_and_interval_means_against_the_measured_acceleration(self):
        # The model torque is the one held over the interval (sent at its start, evaluated by
        # Inverse Dynamics at its middle), not the mean with the next packet's.
        i, s, c = self.inputs, self.system, self.context
        self.simulator.AdvanceTo(0.5 * T)  # the tick at t = 0 holds the inputs of setUp
        tau, ff, a_cmd = np.array([9.0, 0.0]), np.array([2.0, 1.5]), np.array([3.0, 1.0])
        s.get_torque_measured_input_port().FixValue(c, tau)
        s.get_feedforward_torque_input_port().FixValue(c, ff)
        s.get_acceleration_command_input_port().FixValue(c, a_cmd)
        self.velocity.FixValue(c, [0.3, 0.1])  # a = [-10, 5] rad/s^2 over the interval
        a = np.array([-10.0, 5.0])
        expected = i["ff"] + i["g"] + i["M"] @ (a - 0.5 * (a_cmd + i["a"]))
        np.testing.assert_allclose(self.residual(), 0.5 * (tau + i["tau"]) - expected,
                                   rtol=1e-12)

    def test_a_lagging_neighbour_is_coupling_not_contact(self):
        # Joint 0 falls 2 rad/s^2 behind its command; joint 1 follows its own exactly. Joint
        # 1's spring carries the coupling M_10 (a_0 - a_cmd_0) and nothing else: residual 0
        # (the diagonal correction alone would read M_10 x 2 = 0.6 N m as a contact).
        i, s, c = self.inputs, self.system, self.context
        model = i["ff"] + i["g"]
        lag = np.array([-2.0, 0.0])  # rad/s^2, measured minus commanded
        s.get_torque_measured_input_port().FixValue(c, model + i["M"] @ lag)
        self.simulator.AdvanceTo(0.5 * T)
        self.velocity.FixValue(c, np.array([0.5, 0.0]) + (i["a"] + lag) * T)
        np.testing.assert_allclose(self.residual(), [0.0, 0.0], atol=1e-12)

    def test_ports_and_bad_period(self):
        names = [self.system.get_input_port(k).get_name()
                 for k in range(self.system.num_input_ports())]
        self.assertEqual(names, ["torque_measured", "velocity_measured", "feedforward_torque",
                                 "gravity_torque", "mass_matrix", "acceleration_command"])
        self.assertEqual(self.system.get_residual_output_port().size(), 2)
        with self.assertRaisesRegex(ValueError, "period"):
            ContactResidual(2, 0.0)


if __name__ == "__main__":
    unittest.main()
