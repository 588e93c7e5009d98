"""The Multi-Loop loops compute their law once per tick in one output port, `bundle`, read by
the named outputs (its fields) and the update: the bundle must follow every input, the time
and the state, it must be computed once per tick, and the declared prerequisites must keep the
feedthrough the one-tick chain needs (and drop the rest)."""

import unittest
from unittest import mock

import numpy as np

from r2_drake import layout
from r2_drake.multiloop import (
    CurrentLoop,
    ImpedanceLoop,
    PositionLoop,
    TorqueLoop,
    VelocityLoop,
)
from r2_drake.multiloop.config import (
    CurrentLoopConfig,
    ImpedanceLoopConfig,
    PositionLoopConfig,
    TorqueLoopConfig,
    VelocityLoopConfig,
)
from r2_drake.multiloop.kernels import current as current_kernel
from r2_drake.multiloop.kernels import impedance as impedance_kernel
from r2_drake.multiloop.kernels import position as position_kernel
from r2_drake.multiloop.kernels import torque as torque_kernel
from r2_drake.multiloop.kernels import velocity as velocity_kernel
from tests.unit.multiloop_fixtures import N, T, actuators, updated

# Field scales that reach the limits of `actuators()` (current 5/10 A, speed 200/160 rad/s...).
SCALES = {"current_desired": 8.0, "motor_velocity": 150.0, "motor_velocity_desired": 250.0,
          "motor_acceleration_desired": 1000.0, "motor_position": 120.0, "torque_desired": 20.0,
          "stiffness": 500.0, "damping": 10.0, "torque_limit": 5.0, "electrical_angle": 10.0}
NONNEGATIVE = {"stiffness", "damping", "torque_limit"}


def loops():
    """name: (loop, {input port: its layout, or None for a plain vector}, (the kernel
    module, its law))."""
    model = actuators()
    sensed, rigid = layout.sensed(N, True), layout.sensed(N, False)
    encoder = layout.encoder(N)
    current = {"current_command": layout.velocity(N), "phase_currents": layout.phase_currents(N),
               "encoder": encoder, "sensed": sensed,
               "applied_voltage": layout.Layout((("applied_voltage", N),))}
    return {
        "CurrentLoop": (CurrentLoop(
            [CurrentLoopConfig(period=T, kp=2.0, ki=100.0),
             CurrentLoopConfig(period=T, current_feedback=False)], model, series_elastic=True),
            current, (current_kernel, "current_law")),
        "VelocityLoop": (
            VelocityLoop([VelocityLoopConfig(period=T)] * 2, model, series_elastic=True),
            {"velocity_command": layout.torque(N), "encoder": encoder, "sensed": sensed},
            (velocity_kernel, "velocity_law")),
        "VelocityLoop rigid": (
            VelocityLoop([VelocityLoopConfig(period=T)] * 2, model, series_elastic=False),
            {"velocity_command": layout.position(N), "encoder": encoder, "sensed": rigid},
            (velocity_kernel, "velocity_law")),
        "TorqueLoop": (TorqueLoop([TorqueLoopConfig(period=T)] * 2, model),
                       {"torque_command": layout.impedance(N), "sensed": sensed},
                       (torque_kernel, "torque_law")),
        "ImpedanceLoop": (ImpedanceLoop(
            [ImpedanceLoopConfig(period=T, ki=40.0, integrator_enabled=True,
                                 max_extrapolation=0.001), ImpedanceLoopConfig(period=T)]),
            {"sensed": sensed, "desired_state": None, "dynamics": layout.dynamics(N)},
            (impedance_kernel, "impedance_law")),
        "PositionLoop": (PositionLoop(
            [PositionLoopConfig(period=T, ki=10.0, max_extrapolation=0.001)] * 2, model),
            {"sensed": rigid, "desired_state": None}, (position_kernel, "position_law")),
    }


def random_field(name, size, rng):
    value = rng.normal(0.0, SCALES.get(name, 1.0), size)
    return np.abs(value) if name in NONNEGATIVE else value


def random_input(port, fields, rng):
    """A value for `port`: each field of its layout `fields` at that field's scale."""
    if fields is None:
        return random_field(port.get_name(), port.size(), rng)
    return fields.pack(**{name: random_field(name, size, rng) for name, size in fields.fields})


def outputs(system, context):
    return {system.get_output_port(i).get_name(): system.get_output_port(i).Eval(context).copy()
            for i in range(system.num_output_ports())}


def fix_random_inputs(loop, fields, context, rng):
    ports = [loop.get_input_port(i) for i in range(loop.num_input_ports())]
    for port in ports:
        port.FixValue(context, random_input(port, fields[port.get_name()], rng))
    return ports


class CacheTest(unittest.TestCase):
    def test_law_follows_inputs_time_and_state(self):
        """After any change, outputs and update equal those of a context with no cache."""
        rng = np.random.default_rng(3)
        for name, (loop, fields, _) in loops().items():
            with self.subTest(loop=name):
                context = loop.CreateDefaultContext()
                ports = fix_random_inputs(loop, fields, context, rng)
                for k in range(60):
                    outputs(loop, context)  # fills the cache
                    change = k % 4
                    if change == 0:
                        port = ports[rng.integers(len(ports))]
                        port.FixValue(context, random_input(port, fields[port.get_name()], rng))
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
                    update = updated(loop, context)
                    reference = updated(loop, fresh)
                    for i in range(update.num_groups()):
                        np.testing.assert_array_equal(update.get_vector(i).value(),
                                                      reference.get_vector(i).value(), f"{k}")
                    context.SetDiscreteState(update)

    def test_bundle_once_per_tick(self):
        """All outputs and the update of a tick run the law once; the named outputs are the
        bundle's fields."""
        rng = np.random.default_rng(5)
        for name, (loop, fields, (module, law)) in loops().items():
            with self.subTest(loop=name):
                context = loop.CreateDefaultContext()
                fix_random_inputs(loop, fields, context, rng)
                with mock.patch.object(module, law, wraps=getattr(module, law)) as calls:
                    for tick in range(1, 4):
                        values = outputs(loop, context)
                        update = updated(loop, context)
                        self.assertEqual(calls.call_count, tick)
                        bundle = values.pop("bundle")
                        for output, value in values.items():
                            if output in {f for f, _ in loop.layout.fields}:
                                np.testing.assert_array_equal(
                                    value, loop.layout.get(bundle, output), output)
                        context.SetDiscreteState(update)
                        context.SetTime(context.get_time() + T)

    def test_one_discrete_state_group(self):
        n = N
        crumbs = layout.crumbs_size(n)
        # CurrentLoop: I and p (one joint each kind here), the over-current ticks, the fault,
        # the estimate and speed the update saw, the implausible ticks, and the sensor
        # checks' ticks, two residuals, two positions and primed flag, the torque check's
        # residual and ticks, the command the law held.
        sizes = {"CurrentLoop": 16 * n, "VelocityLoop": n, "VelocityLoop rigid": n,
                 "TorqueLoop": 2 * n, "ImpedanceLoop": crumbs + 7 * n,
                 "PositionLoop": crumbs + n}
        for name, (loop, _, _) in loops().items():
            with self.subTest(loop=name):
                context = loop.CreateDefaultContext()
                self.assertEqual(context.num_discrete_state_groups(), 1)
                self.assertEqual(context.get_discrete_state(0).size(), sizes[name])
        for feedback in (True, False):  # only I, or only p; then the rest
            loop = CurrentLoop([CurrentLoopConfig(period=T, current_feedback=feedback)] * 2,
                               actuators(), series_elastic=True)
            self.assertEqual(loop.CreateDefaultContext().get_discrete_state(0).size(), 15 * n)

    def test_feedthrough(self):
        systems = {name: loop for name, (loop, _, _) in loops().items()}

        def feeds(system, input_name, output_name):
            return system.HasDirectFeedthrough(system.GetInputPort(input_name).get_index(),
                                               system.GetOutputPort(output_name).get_index())

        # The one-tick chain: a sample reaches the voltage through every loop in the tick.
        self.assertTrue(feeds(systems["ImpedanceLoop"], "sensed", "torque_desired"))
        self.assertTrue(feeds(systems["ImpedanceLoop"], "sensed", "bundle"))
        self.assertTrue(feeds(systems["TorqueLoop"], "torque_command", "bundle"))
        self.assertTrue(feeds(systems["TorqueLoop"], "torque_command",
                              "motor_velocity_desired"))
        self.assertTrue(feeds(systems["VelocityLoop"], "velocity_command", "bundle"))
        self.assertTrue(feeds(systems["VelocityLoop"], "velocity_command", "current_desired"))
        self.assertTrue(feeds(systems["CurrentLoop"], "current_command", "bundle"))
        self.assertTrue(feeds(systems["CurrentLoop"], "current_command", "voltage"))
        self.assertTrue(feeds(systems["CurrentLoop"], "phase_currents", "voltage"))
        self.assertTrue(feeds(systems["PositionLoop"], "desired_state", "bundle"))
        self.assertTrue(feeds(systems["PositionLoop"], "desired_state",
                              "motor_velocity_desired"))
        # Outputs that are functions of one input declare only that one.
        torque = systems["TorqueLoop"]
        self.assertFalse(feeds(torque, "torque_command", "torque_measured"))
        self.assertTrue(feeds(torque, "sensed", "torque_measured"))
        current = systems["CurrentLoop"]
        for input_name in ("sensed", "phase_currents", "encoder"):
            self.assertFalse(feeds(current, input_name, "current_limited"), input_name)
        self.assertTrue(feeds(current, "current_command", "current_limited"))
        # A sensorless CurrentLoop never reads its phase inputs (nor the electrical angle).
        sensorless = CurrentLoop([CurrentLoopConfig(period=T, current_feedback=False)] * 2,
                                 actuators(), series_elastic=True)
        for output in ("bundle", "voltage", "voltage_saturated", "current_limited"):
            self.assertFalse(feeds(sensorless, "phase_currents", output), output)
            self.assertFalse(feeds(sensorless, "encoder", output), output)
        self.assertTrue(feeds(sensorless, "sensed", "voltage"))
        self.assertTrue(feeds(sensorless, "sensed", "bundle"))

    def test_feedthrough_exact(self):
        """Every output feeds through from exactly the inputs it reads: the bundle and its
        fields from every input but applied_voltage (read by the update only); torque_measured
        from sensed; current_limited from current_command."""
        only = {"torque_measured": {"sensed"}, "current_limited": {"current_command"}}
        sensorless = CurrentLoop([CurrentLoopConfig(period=T, current_feedback=False)] * 2,
                                 actuators(), series_elastic=True)
        systems = {name: loop for name, (loop, _, _) in loops().items()}
        systems["CurrentLoop sensorless"] = sensorless
        for name, system in systems.items():
            with self.subTest(loop=name):
                inputs = {system.get_input_port(i).get_name()
                          for i in range(system.num_input_ports())} - {"applied_voltage"}
                if name == "CurrentLoop sensorless":
                    inputs -= {"phase_currents", "encoder"}
                for o in range(system.num_output_ports()):
                    output = system.get_output_port(o).get_name()
                    fed = {system.get_input_port(i).get_name()
                           for i in range(system.num_input_ports())
                           if system.HasDirectFeedthrough(i, o)}
                    self.assertEqual(fed, only.get(output, inputs), output)

    def test_negative_torque_limit_raises(self):
        loop = loops()["ImpedanceLoop"][0]
        context = loop.CreateDefaultContext()
        for i in range(loop.num_input_ports()):
            loop.get_input_port(i).FixValue(context, np.zeros(loop.get_input_port(i).size()))
        loop.get_dynamics_input_port().FixValue(
            context, layout.dynamics(N).pack(torque_limit=[1.0, -0.5]))
        with self.assertRaisesRegex(ValueError, "torque_limit"):
            loop.get_torque_desired_output_port().Eval(context)
        with self.assertRaisesRegex(ValueError, "torque_limit"):
            updated(loop, context)


if __name__ == "__main__":
    unittest.main()
