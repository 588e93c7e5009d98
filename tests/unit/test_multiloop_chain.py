"""The Multi-Loop chains: one-tick latency, and loops closed on a small self-made joint."""

import dataclasses
import unittest

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, Multiplexer, Sine

from r2_drake import layout
from r2_drake.multiloop import (
    ActuatorModel,
    CurrentLoop,
    VelocityLoop,
    load_multiloop_gains,
)
from r2_drake.multiloop.wiring import (
    add_rigid_loops,
    add_series_elastic_loops,
    connect_driver_signals,
)
from tests.multiloop_test_plant import JointTestPlant, JointTestPlantParams

GAINS = load_multiloop_gains()
T = 0.0002
# The neck's drive train (models/r2/actuation.yaml) turning a 0.05 kg m^2 head.
NECK = JointTestPlantParams(
    series_elastic=False, gear_ratio=100.0, rotor_inertia=5e-6, torque_constant=0.03,
    back_emf_constant=0.03, resistance=1.5, inductance=6e-4, coulomb_friction=0.003,
    viscous_friction=2e-5, link_inertia=0.05)
# An arm elbow joint (series-elastic) with a 0.05 kg m^2 link.
ELBOW = JointTestPlantParams()


def belief(p: JointTestPlantParams, velocity_limit, n=1, **overrides) -> ActuatorModel:
    """The controller's ActuatorModel of n copies of a test plant (exact unless overridden)."""
    values = dict(
        gear_ratio=[p.gear_ratio], rotor_inertia=[p.rotor_inertia],
        torque_constant=[p.torque_constant], back_emf_constant=[p.back_emf_constant],
        resistance=[p.resistance], inductance=[p.inductance], bus_voltage=[48.0],
        coulomb_friction=[p.coulomb_friction], viscous_friction=[p.viscous_friction],
        current_limit=[5.0], velocity_limit=[velocity_limit],
        spring_stiffness=[p.spring_stiffness if p.series_elastic else 0.0],
        position_lower=[-1.0], position_upper=[1.0])
    values.update(overrides)
    return ActuatorModel(**{name: list(value) * n for name, value in values.items()})


def connect_sensors(builder, plant, loops):
    """Wire the test plant's sensor vectors into every loop of a chain that reads them."""
    connect_driver_signals(builder, loops, sensed=plant.GetOutputPort("sensed"),
                           encoder=plant.GetOutputPort("encoder"),
                           phase_currents=plant.GetOutputPort("phase_currents"))


def constant(builder, port, value):
    source = builder.AddSystem(ConstantVectorSource(np.asarray(value, dtype=float)))
    builder.Connect(source.get_output_port(), port)


class LatencyTest(unittest.TestCase):
    """A position sample taken at tick k changes the bridge voltage held from tick k on."""

    def voltages(self, change_at):
        builder = DiagramBuilder()
        loops = add_series_elastic_loops(builder, GAINS.for_groups(["arm_elbow"] * 2),
                                         belief(ELBOW, 2.5, n=2), latch=True)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        root = simulator.get_mutable_context()
        sensed = layout.sensed(2, series_elastic=True)
        at_rest = sensed.pack(position=[0.0, 0.0], velocity=[0.0, 0.0],
                              spring_deflection=[0.0, 0.0], motor_velocity=[0.0, 0.0])
        inputs = {
            loops.impedance: dict(sensed=at_rest, desired_state=[0.01, -0.02, 0.0, 0.0],
                                  dynamics=layout.dynamics(2).pack(
                                      stiffness=[300, 300], damping=[5, 5],
                                      torque_limit=[50, 50], torque_feedforward=[0, 0],
                                      gravity_torque=[1, 1])),
            loops.torque: dict(sensed=at_rest),
            loops.velocity: dict(encoder=layout.encoder(2).pack(motor_position=[0.0, 0.0]),
                                 sensed=at_rest),
            loops.current: dict(phase_currents=layout.phase_currents(2).pack(
                                    phase_current_a=[0.0, 0.0], phase_current_b=[0.0, 0.0]),
                                encoder=layout.encoder(2).pack(electrical_angle=[0.0, 0.0]),
                                sensed=at_rest),
        }
        for system, values in inputs.items():
            context = system.GetMyMutableContextFromRoot(root)
            for name, value in values.items():
                system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
        held = []
        for k in range(12):
            if k == change_at:  # half a tick before tick k: the next sample is the new one
                simulator.AdvanceTo((k - 0.5) * T)
                # The impedance loop's link position sample (only it reads position).
                moved = at_rest.copy()
                moved[sensed.slice("position")] = [0.005, 0.0]
                loops.impedance.get_sensed_input_port().FixValue(
                    loops.impedance.GetMyMutableContextFromRoot(root), moved)
            simulator.AdvanceTo((k + 0.5) * T)  # read the hold between ticks k and k+1
            held.append(loops.voltage.Eval(loops.latch.GetMyContextFromRoot(root)).copy())
        return np.array(held)

    def test_one_tick(self):
        reference, changed = self.voltages(change_at=None), self.voltages(change_at=6)
        np.testing.assert_array_equal(changed[:6], reference[:6])  # causal: nothing earlier
        difference = np.abs(changed - reference)
        self.assertGreater(difference[6, 0], 1e-3)  # joint 0's voltage moves AT tick 6
        np.testing.assert_array_equal(difference[:, 1], 0.0)  # joint 1 untouched
        # A latched (per-loop sample-and-hold) chain would show nothing until tick 6 + 3.


class ClosedLoopTest(unittest.TestCase):
    def simulate(self, builder, duration):
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.AdvanceTo(duration)
        return simulator.get_context()

    def test_rigid_chain_tracks_position_step(self):
        for group, params, tolerance in (("neck", NECK, 2e-3),
                                         ("wrist", dataclasses.replace(
                                             NECK, period=0.002, substeps=100,
                                             resistance=2.0, inductance=5e-4,
                                             torque_constant=0.02, back_emf_constant=0.02,
                                             rotor_inertia=2e-6, link_inertia=0.005,
                                             coulomb_friction=0.002, viscous_friction=1e-5),
                                          3e-3)):
            with self.subTest(group=group):
                builder = DiagramBuilder()
                plant = builder.AddSystem(JointTestPlant(params))
                loops = add_rigid_loops(builder, GAINS.for_groups([group]),
                                        belief(params, 2.0))
                builder.Connect(loops.voltage, plant.get_input_port())
                connect_sensors(builder, plant, loops)
                constant(builder, loops.position.get_desired_state_input_port(), [0.3, 0.0])
                context = self.simulate(builder, 0.6)
                q = plant.GetOutputPort("position_measured").Eval(
                    plant.GetMyContextFromRoot(context))[0]
                self.assertLess(abs(q - 0.3), tolerance)
                self.assertEqual(loops.velocity.get_hardstop_active_output_port().Eval(
                    loops.velocity.GetMyContextFromRoot(context))[0], 0.0)

    def test_series_elastic_chain_holds_impedance(self):
        builder = DiagramBuilder()
        plant = builder.AddSystem(JointTestPlant(dataclasses.replace(ELBOW, load_torque=-5.0)))
        loops = add_series_elastic_loops(builder, GAINS.for_groups(["arm_elbow"]),
                                         belief(ELBOW, 2.5))
        builder.Connect(loops.voltage, plant.get_input_port())
        connect_sensors(builder, plant, loops)
        impedance = loops.impedance
        constant(builder, impedance.get_desired_state_input_port(), [0.1, 0.0])
        constant(builder, impedance.get_dynamics_input_port(), layout.dynamics(1).pack(
            stiffness=[200.0], damping=[4.5], torque_limit=[40.0], torque_feedforward=[0.0],
            gravity_torque=[5.0]))
        context = self.simulate(builder, 1.0)
        plant_context = plant.GetMyContextFromRoot(context)
        q = plant.GetOutputPort("position_measured").Eval(plant_context)[0]
        deflection = plant.GetOutputPort("spring_deflection").Eval(plant_context)[0]
        self.assertLess(abs(q - 0.1), 1e-3)  # gravity compensated: no steady offset
        self.assertAlmostEqual(ELBOW.spring_stiffness * deflection, 5.0, delta=0.05)

    def test_friction_feedforward_halves_velocity_error(self):
        errors = {}
        for on in (False, True):
            errors[on] = self.rms_velocity_error(on)
        self.assertLess(errors[True], 0.5 * errors[False], errors)

    def rms_velocity_error(self, friction_feedforward):
        gains = GAINS.for_groups(["neck"])[0]
        velocity = dataclasses.replace(gains.velocity, friction_feedforward=friction_feedforward)
        model = belief(NECK, 2.0)
        builder = DiagramBuilder()
        plant = builder.AddSystem(JointTestPlant(NECK))
        loop = builder.AddSystem(VelocityLoop([velocity], model, series_elastic=False))
        current = builder.AddSystem(CurrentLoop([gains.current], model, series_elastic=False))
        builder.Connect(loop.get_bundle_output_port(), current.get_current_command_input_port())
        builder.Connect(current.get_voltage_output_port(), plant.get_input_port())
        for port in ("encoder", "sensed"):
            builder.Connect(plant.GetOutputPort(port), loop.GetInputPort(port))
        for port in ("phase_currents", "encoder", "sensed"):
            builder.Connect(plant.GetOutputPort(port), current.GetInputPort(port))
        sine = builder.AddSystem(Sine(30.0, 2 * np.pi * 2.0, 0.0, 1))  # 30 rad/s motor, 2 Hz
        # [w_des, alpha_des] placed in the PositionLoop bundle a rigid VelocityLoop reads.
        fields = layout.velocity_command(1, series_elastic=False)
        command = builder.AddSystem(Multiplexer([1, 1]))
        place = builder.AddSystem(MatrixGain(np.hstack(
            [fields.selector(name).T for name in ("motor_velocity_desired",
                                                   "motor_acceleration_desired")])))
        builder.Connect(sine.get_output_port(0), command.get_input_port(0))
        builder.Connect(sine.get_output_port(1), command.get_input_port(1))
        builder.Connect(command.get_output_port(0), place.get_input_port())
        builder.Connect(place.get_output_port(), loop.get_velocity_command_input_port())
        diagram = builder.Build()
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        squared, count = 0.0, 0
        for k in range(1, 3751):  # 0.75 s; score the last 0.5 s (one full period)
            simulator.AdvanceTo(k * T)
            if k > 1250:
                error = (sine.get_output_port(0).Eval(sine.GetMyContextFromRoot(context))[0]
                         - plant.GetOutputPort("motor_velocity").Eval(
                             plant.GetMyContextFromRoot(context))[0])
                squared, count = squared + error**2, count + 1
        return np.sqrt(squared / count)

    def test_sensorless_current_loop_tracks(self):
        for feedback, resistance, tolerance in ((False, 1.5, 0.02), (True, 1.05, 0.01)):
            with self.subTest(current_feedback=feedback, believed_resistance=resistance):
                builder = DiagramBuilder()
                plant = builder.AddSystem(JointTestPlant(NECK))
                config = dataclasses.replace(GAINS.neck.current, current_feedback=feedback)
                loop = builder.AddSystem(CurrentLoop(
                    [config], belief(NECK, 2.0, resistance=[resistance]), series_elastic=False))
                builder.Connect(loop.get_voltage_output_port(), plant.get_input_port())
                for port in ("encoder", "sensed") + (("phase_currents",) if feedback else ()):
                    builder.Connect(plant.GetOutputPort(port), loop.GetInputPort(port))
                constant(builder, loop.get_current_command_input_port(),
                         layout.velocity(1).pack(current_desired=[1.0]))
                context = self.simulate(builder, 0.02)  # the rotor spins up meanwhile
                plant_context = plant.GetMyContextFromRoot(context)
                self.assertGreater(plant.GetOutputPort("motor_velocity").Eval(
                    plant_context)[0], 40.0)  # k_e w ~ R i: the back-EMF feedforward matters
                current = plant.GetOutputPort("current").Eval(plant_context)[0]
                self.assertAlmostEqual(current, 1.0, delta=tolerance)


if __name__ == "__main__":
    unittest.main()
