"""The Multi-Loop loops compute their law once per tick in a cache entry shared by the outputs
and the update: the cache must follow every input, the time and the state, and the declared
prerequisites must keep the feedthrough the one-tick chain needs (and drop the rest)."""

import unittest

import numpy as np

from r2_drake.multiloop import CurrentLoop, ImpedanceLoop, PositionLoop, TorqueLoop, VelocityLoop
from r2_drake.multiloop.config import (
    CurrentLoopConfig,
    ImpedanceLoopConfig,
    PositionLoopConfig,
    TorqueLoopConfig,
    VelocityLoopConfig,
)
from tests.test_multiloop_loops import actuators

T = 0.0002
# Input scales that reach the limits of `actuators()` (current 5/10 A, speed 200/160 rad/s...).
SCALES = {"current_desired": 8.0, "motor_velocity": 150.0, "motor_velocity_desired": 250.0,
          "motor_acceleration_desired": 1000.0, "motor_position": 120.0, "torque_desired": 20.0,
          "stiffness": 500.0, "damping": 10.0, "torque_limit": 5.0, "electrical_angle": 10.0}
NONNEGATIVE = {"stiffness", "damping", "torque_limit"}


def loops():
    model = actuators()
    return {
        "CurrentLoop": CurrentLoop(
            [CurrentLoopConfig(period=T, kp=2.0, ki=100.0),
             CurrentLoopConfig(period=T, current_feedback=False)], model),
        "VelocityLoop": VelocityLoop([VelocityLoopConfig(period=T)] * 2, model),
        "TorqueLoop": TorqueLoop([TorqueLoopConfig(period=T)] * 2, model),
        "ImpedanceLoop": ImpedanceLoop(
            [ImpedanceLoopConfig(period=T, ki=40.0, integrator_enabled=True,
                                 max_extrapolation=0.001), ImpedanceLoopConfig(period=T)]),
        "PositionLoop": PositionLoop(
            [PositionLoopConfig(period=T, ki=10.0, max_extrapolation=0.001)] * 2, model),
    }


def random_input(port, rng):
    value = rng.normal(0.0, SCALES.get(port.get_name(), 1.0), port.size())
    return np.abs(value) if port.get_name() in NONNEGATIVE else value


def outputs(system, context):
    return {system.get_output_port(i).get_name(): system.get_output_port(i).Eval(context).copy()
            for i in range(system.num_output_ports())}


class CacheTest(unittest.TestCase):
    def test_law_follows_inputs_time_and_state(self):
        """After any change, outputs and update equal those of a context with no cache."""
        rng = np.random.default_rng(3)
        for name, loop in loops().items():
            with self.subTest(loop=name):
                context = loop.CreateDefaultContext()
                ports = [loop.get_input_port(i) for i in range(loop.num_input_ports())]
                for port in ports:
                    port.FixValue(context, random_input(port, rng))
                for k in range(60):
                    outputs(loop, context)  # fills the cache
                    change = k % 4
                    if change == 0:
                        port = ports[rng.integers(len(ports))]
                        port.FixValue(context, random_input(port, rng))
                    elif change == 1:
                        context.SetTime(context.get_time() + rng.choice([T, 0.01]))
                    elif change == 2:
                        for i in range(context.num_discrete_state_groups()):
                            group = context.get_mutable_discrete_state(i)
                            group.SetFromVector(rng.normal(0.0, 0.1, group.size()))
                    fresh = loop.CreateDefaultContext()
                    fresh.SetTimeStateAndParametersFrom(context)
                    for port in ports:
                        port.FixValue(fresh, port.Eval(context).copy())
                    expected = outputs(loop, fresh)
                    for output, value in outputs(loop, context).items():
                        np.testing.assert_array_equal(value, expected[output], f"{k} {output}")
                    update = loop.EvalUniquePeriodicDiscreteUpdate(context)
                    reference = loop.EvalUniquePeriodicDiscreteUpdate(fresh)
                    for i in range(update.num_groups()):
                        np.testing.assert_array_equal(update.get_vector(i).value(),
                                                      reference.get_vector(i).value(), f"{k}")
                    context.SetDiscreteState(update)

    def test_feedthrough(self):
        systems = loops()

        def feeds(system, input_name, output_name):
            return system.HasDirectFeedthrough(system.GetInputPort(input_name).get_index(),
                                               system.GetOutputPort(output_name).get_index())

        # The one-tick chain: a sample reaches the voltage through every loop in the tick.
        self.assertTrue(feeds(systems["ImpedanceLoop"], "position_measured", "torque_desired"))
        self.assertTrue(feeds(systems["TorqueLoop"], "torque_desired",
                              "motor_velocity_desired"))
        self.assertTrue(feeds(systems["VelocityLoop"], "motor_velocity_desired",
                              "current_desired"))
        self.assertTrue(feeds(systems["CurrentLoop"], "current_desired", "voltage"))
        self.assertTrue(feeds(systems["CurrentLoop"], "phase_current_a", "voltage"))
        self.assertTrue(feeds(systems["PositionLoop"], "desired_state",
                              "motor_velocity_desired"))
        # Outputs that are functions of one input declare only that one.
        torque = systems["TorqueLoop"]
        self.assertFalse(feeds(torque, "torque_desired", "torque_measured"))
        self.assertFalse(feeds(torque, "torque_desired", "motor_acceleration_desired"))
        self.assertFalse(feeds(torque, "acceleration_desired", "motor_velocity_desired"))
        self.assertFalse(feeds(systems["CurrentLoop"], "motor_velocity", "current_limited"))
        # A sensorless CurrentLoop never reads its phase inputs.
        sensorless = CurrentLoop([CurrentLoopConfig(period=T, current_feedback=False)] * 2,
                                 actuators())
        self.assertFalse(feeds(sensorless, "phase_current_a", "voltage"))
        self.assertTrue(feeds(sensorless, "motor_velocity", "voltage"))

    def test_negative_torque_limit_raises(self):
        loop = loops()["ImpedanceLoop"]
        context = loop.CreateDefaultContext()
        for i in range(loop.num_input_ports()):
            loop.get_input_port(i).FixValue(context, np.zeros(loop.get_input_port(i).size()))
        loop.get_torque_limit_input_port().FixValue(context, [1.0, -0.5])
        with self.assertRaisesRegex(ValueError, "torque_limit"):
            loop.get_torque_desired_output_port().Eval(context)
        with self.assertRaisesRegex(ValueError, "torque_limit"):
            loop.EvalUniquePeriodicDiscreteUpdate(context)


if __name__ == "__main__":
    unittest.main()
