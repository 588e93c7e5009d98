"""Plant sensors: encoder counts, link position, deflection torque, phase currents, noise."""

import dataclasses
import unittest

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from r2_drake.bench.stand import add_stand, stand_joint
from r2_drake.model.actuation import load_actuation
from r2_drake.multiloop.phase_currents import q_current_from_phases
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.link_position_sensor import LinkPositionSensor
from r2_drake.plant.motor_encoder import MotorEncoder
from r2_drake.plant.phase_current_sensor import PhaseCurrentSensor
from r2_drake.plant.spring_deflection_sensor import SpringDeflectionSensor

T = 0.0002
ACTUATION = load_actuation()
LEG = "r2/left_leg/joint3"
NECK = "r2/neck/joint0"


def stand_plant(name):
    plant = MultibodyPlant(T)
    add_stand(plant, stand_joint(name, actuation=ACTUATION), ACTUATION)
    plant.Finalize()
    return plant


def outputs(system):
    return {system.get_output_port(i).get_name(): system.get_output_port(i).size()
            for i in range(system.num_output_ports())}


class SensorTest(unittest.TestCase):
    def setUp(self):
        self.plant = stand_plant(LEG)  # state [motor, spring, motor rate, spring rate]
        self.group = ACTUATION.group_of(LEG)

    def make(self, cls, **config):
        system = cls(self.plant, [LEG], actuation=ACTUATION,
                     config=SensorConfig(period=T, **config))
        context = system.CreateDefaultContext()
        return system, context

    def test_ports(self):
        self.assertEqual(outputs(self.make(MotorEncoder)[0]), {
            "counts": 1, "motor_position": 1, "motor_velocity": 1, "electrical_angle": 1})
        self.assertEqual(outputs(self.make(LinkPositionSensor)[0]),
                         {"position_measured": 1, "velocity_measured": 1})
        self.assertEqual(outputs(self.make(SpringDeflectionSensor)[0]),
                         {"spring_deflection": 1, "torque_measured": 1})
        phases, _ = self.make(PhaseCurrentSensor)
        self.assertEqual(outputs(phases), {
            "phase_current_a": 1, "phase_current_b": 1, "phase_current_c": 1})
        self.assertEqual(phases.get_motor_current_input_port().size(), 1)
        self.assertEqual(phases.get_state_input_port().size(), 4)

    def test_encoder_counts_are_whole_and_within_one_count(self):
        encoder, context = self.make(MotorEncoder)
        g = self.group
        count = 2 * np.pi / g.encoder_counts_per_rev
        for motor in (-0.3, 0.0, 1e-6, 0.123456):
            encoder.get_state_input_port().FixValue(context, [motor, 0.01, 0.5, 0.0])
            counts = encoder.get_counts_output_port().Eval(context)[0]
            position = encoder.get_motor_position_output_port().Eval(context)[0]
            truth = g.gear_ratio * motor
            self.assertEqual(counts, np.floor(counts))
            self.assertAlmostEqual(position, counts * count, places=12)
            self.assertTrue(0.0 <= truth - position < count)
            self.assertAlmostEqual(encoder.get_electrical_angle_output_port().Eval(context)[0],
                                   g.pole_pairs * position, places=12)
            self.assertAlmostEqual(encoder.get_motor_velocity_output_port().Eval(context)[0],
                                   g.gear_ratio * 0.5, places=12)
        exact, context = self.make(MotorEncoder, encoder_quantised=False)
        exact.get_state_input_port().FixValue(context, [0.123456, 0.0, 0.0, 0.0])
        self.assertAlmostEqual(exact.get_motor_position_output_port().Eval(context)[0],
                               g.gear_ratio * 0.123456, places=12)

    def test_link_position_is_motor_plus_spring_quantised(self):
        sensor, context = self.make(LinkPositionSensor, link_position_resolution=1e-3)
        sensor.get_state_input_port().FixValue(context, [0.5004, 0.0123, 0.2, -0.05])
        self.assertAlmostEqual(sensor.get_position_measured_output_port().Eval(context)[0],
                               0.513, places=12)
        self.assertAlmostEqual(sensor.get_velocity_measured_output_port().Eval(context)[0],
                               0.15, places=12)
        rigid = stand_plant(NECK)
        sensor = LinkPositionSensor(rigid, [NECK], actuation=ACTUATION,
                                    config=SensorConfig())
        context = sensor.CreateDefaultContext()
        sensor.get_state_input_port().FixValue(context, [0.25, -0.5])
        self.assertEqual(sensor.get_position_measured_output_port().Eval(context)[0], 0.25)

    def test_deflection_gives_joint_torque(self):
        sensor, context = self.make(SpringDeflectionSensor, deflection_resolution=1e-5)
        sensor.get_state_input_port().FixValue(context, [0.7, 0.004321, 0.0, 0.0])
        deflection = sensor.get_spring_deflection_output_port().Eval(context)[0]
        self.assertAlmostEqual(deflection, -0.00432, places=12)  # motor - link
        self.assertAlmostEqual(sensor.get_torque_measured_output_port().Eval(context)[0],
                               self.group.spring_stiffness * deflection, places=9)
        with self.assertRaisesRegex(ValueError, "no series spring"):
            SpringDeflectionSensor(stand_plant(NECK), [NECK], actuation=ACTUATION,
                                   config=SensorConfig())

    def test_phase_currents_sum_to_zero_and_reconstruct_iq(self):
        sensor, context = self.make(PhaseCurrentSensor)
        g = self.group
        rng = np.random.default_rng(3)
        for _ in range(20):
            motor, i_q = rng.uniform(-2, 2), rng.uniform(-20, 20)
            sensor.get_state_input_port().FixValue(context, [motor, 0.0, 0.0, 0.0])
            sensor.get_motor_current_input_port().FixValue(context, [i_q])
            a = sensor.get_phase_current_a_output_port().Eval(context)[0]
            b = sensor.get_phase_current_b_output_port().Eval(context)[0]
            c = sensor.get_phase_current_c_output_port().Eval(context)[0]
            self.assertAlmostEqual(a + b + c, 0.0, places=12)
            self.assertLessEqual(max(abs(a), abs(b), abs(c)), abs(i_q) + 1e-12)
            theta_e = g.pole_pairs * g.gear_ratio * motor
            self.assertAlmostEqual(q_current_from_phases(a, b, theta_e), i_q, places=9)

    def test_unknown_joint_raises(self):
        with self.assertRaisesRegex(ValueError, "has no actuator"):
            MotorEncoder(self.plant, ["r2/left_leg/joint9"], actuation=ACTUATION,
                         config=SensorConfig())
        with self.assertRaisesRegex(ValueError, "link_position_noise"):
            self.make(LinkPositionSensor, link_position_noise=-1.0)


class SensorNoiseTest(unittest.TestCase):
    """Noise in a simulation: seeded, reproducible from Initialize, of the configured size."""

    def run_noise(self, config, duration=0.2):
        plant = stand_plant(LEG)
        builder = DiagramBuilder()
        sensor = builder.AddSystem(SpringDeflectionSensor(
            plant, [LEG], actuation=ACTUATION, config=config))
        state = builder.AddSystem(ConstantVectorSource([0.0, -0.001, 0.0, 0.0]))
        builder.Connect(state.get_output_port(), sensor.get_state_input_port())
        log = LogVectorOutput(sensor.get_spring_deflection_output_port(), builder, T)
        simulator = Simulator(builder.Build())
        results = []
        for _ in range(2):
            simulator.get_mutable_context().SetTime(0.0)
            log.FindMutableLog(simulator.get_context()).Clear()
            simulator.Initialize()
            simulator.AdvanceTo(duration)
            results.append(log.FindLog(simulator.get_context()).data()[0].copy())
        return results

    def test_seeded_noise(self):
        config = SensorConfig(period=T, seed=7, deflection_noise=1e-4)
        first, again = self.run_noise(config)
        np.testing.assert_array_equal(first, again)  # reproducible from Initialize
        self.assertAlmostEqual(np.mean(first), 0.001, delta=3e-5)
        self.assertAlmostEqual(np.std(first), 1e-4, delta=1e-5)
        other, _ = self.run_noise(dataclasses.replace(config, seed=8))
        self.assertFalse(np.array_equal(first, other))
        quiet, _ = self.run_noise(dataclasses.replace(config, deflection_noise=0.0))
        np.testing.assert_array_equal(quiet, np.full_like(quiet, 0.001))


if __name__ == "__main__":
    unittest.main()
