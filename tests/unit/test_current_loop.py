"""The CurrentLoop on its own: ports, the deadbeat update, sensorless prediction, and the
drive safety (the NaN latch, the over-current trip, the phase plausibility check).

Inputs are built with the layouts' `pack`; the fields a test does not set are NaN."""

import dataclasses
import unittest

import numpy as np

from r2_drake import layout
from r2_drake.multiloop import CurrentLoop
from r2_drake.multiloop.config import CurrentLoopConfig
from r2_drake.multiloop.phase_currents import phase_currents_from_q
from tests.unit.multiloop_fixtures import ENCODER, SENSED, N, T, actuators, fix, pack, ports, step


class CurrentLoopTest(unittest.TestCase):
    # a = exp(-R T / L) = exp(-0.1) for both joints of `actuators()` (0.5 ohm / 1 mH,
    # 1 ohm / 2 mH); the deadbeat gain R / (1 - a) is 5.2542 and 10.5083 V/A.
    A = np.exp(-0.1)
    GAIN_FF = np.array([0.5, 1.0]) / (1.0 - np.exp(-0.1))
    COMMAND = layout.velocity(N)  # the VelocityLoop's bundle
    PHASES = layout.phase_currents(N)

    def make(self, series_elastic=True, **config):
        cfg = CurrentLoopConfig(period=T, kp=2.0, ki=100.0, **config)
        return CurrentLoop([cfg, dataclasses.replace(cfg, kp=1.0, ki=50.0)], actuators(),
                           series_elastic=series_elastic)

    def test_ports(self):
        loop = self.make()
        inputs, outputs = ports(loop)
        self.assertEqual(inputs, {"current_command": 8, "phase_currents": 4, "encoder": 6,
                                  "sensed": 8, "applied_voltage": 2})
        self.assertEqual(outputs, {"bundle": 34, "voltage": 2, "voltage_saturated": 2,
                                   "current_limited": 2, "joint_fault": 2, "bridge_open": 2})
        self.assertEqual(loop.layout, layout.current(N))
        self.assertEqual(ports(self.make(series_elastic=False))[0]["sensed"], 6)

    def _driven(self, i_q, theta=(0.3, 1.0), command=(1.0, 1.0)):
        loop = self.make()
        context = loop.CreateDefaultContext()
        self._measure(loop, context, i_q, theta)
        fix(loop, context, current_command=pack(self.COMMAND, current_desired=list(command)),
            encoder=pack(ENCODER, electrical_angle=list(theta)),
            sensed=pack(SENSED, motor_velocity=[10.0, -20.0]))
        return loop, context

    def _measure(self, loop, context, i_q, theta=(0.3, 1.0)):
        i_a, i_b = phase_currents_from_q(np.array(i_q, dtype=float), np.array(theta))
        fix(loop, context, phase_currents=pack(self.PHASES, phase_current_a=i_a,
                                               phase_current_b=i_b))

    def test_implausible_input_opens_the_bridge_and_latches(self):
        loop, context = self._driven([0.5, 0.5])
        fault, voltage = loop.get_joint_fault_output_port(), loop.get_voltage_output_port()
        np.testing.assert_array_equal(fault.Eval(context), [0.0, 0.0])
        healthy = voltage.Eval(context)[1]
        step(loop, context)
        i_a, i_b = phase_currents_from_q(np.array([0.5, 0.5]), np.array([0.3, 1.0]))
        fix(loop, context, phase_currents=pack(self.PHASES, phase_current_a=[np.nan, i_a[1]],
                                               phase_current_b=i_b))  # joint 0's sensor fails
        np.testing.assert_array_equal(fault.Eval(context), [2.0, 0.0])
        self.assertEqual(voltage.Eval(context)[0], 0.0)
        self.assertTrue(np.isfinite(voltage.Eval(context)).all())  # the NaN stops here
        step(loop, context)
        self.assertTrue(np.isfinite(context.get_discrete_state(0).value()).all())
        self._measure(loop, context, [0.5, 0.5])  # the sensor is back: the fault stays
        np.testing.assert_array_equal(fault.Eval(context), [2.0, 0.0])
        self.assertEqual(voltage.Eval(context)[0], 0.0)
        self.assertNotEqual(healthy, 0.0)
        self.assertNotEqual(voltage.Eval(context)[1], 0.0)  # joint 1 drives on

    def test_over_current_trips_after_trip_time(self):
        # actuators(): limits 5 and 10 A; trip at 1.2 x for 0.8 ms = 4 ticks of 0.2 ms.
        loop, context = self._driven([6.5, 11.0])  # joint 0 over 6 A, joint 1 under 12 A
        fault, voltage = loop.get_joint_fault_output_port(), loop.get_voltage_output_port()
        for tick in range(1, 4):
            np.testing.assert_array_equal(fault.Eval(context), [0.0, 0.0], f"tick {tick}")
            step(loop, context)
        np.testing.assert_array_equal(fault.Eval(context), [1.0, 0.0])  # the 4th tick over
        self.assertEqual(voltage.Eval(context)[0], 0.0)
        step(loop, context)
        self._measure(loop, context, [1.0, 1.0])
        np.testing.assert_array_equal(fault.Eval(context), [1.0, 0.0])  # latched

    def _primed(self):
        """A driven loop after one quiet tick (no voltage, no current), so its update has
        seen the motor speeds; returns it, its context, and `winding(i)`, the current one
        tick after i with 10 V and 1 V applied (what the update predicts)."""
        loop, context = self._driven([0.0, 0.0], command=(0.0, 0.0))
        loop.get_applied_voltage_input_port().FixValue(context, np.zeros(2))
        step(loop, context)
        applied = np.array([10.0, 1.0])  # joint 0 heads for (10 - 1) / 0.5 = 18 A
        loop.get_applied_voltage_input_port().FixValue(context, applied)
        a, gain = self.A, (1.0 - self.A) / np.array([0.5, 1.0])  # actuators(): R 0.5, 1 ohm
        ke, omega = np.array([0.1, 0.05]), np.array([10.0, -20.0])
        return loop, context, lambda i: a * i + gain * (applied - ke * omega)

    def test_implausible_phases_switch_to_sensorless(self):
        """The update predicts the winding current from its estimate and the applied
        voltage (the current at a tick is what the voltage held over the last one produced);
        phases that disagree by more than 0.1 x the limit for 3 ticks (0.6 ms) are no longer
        believed: the joint runs on the model (fault 3), still driving."""
        loop, context, winding = self._primed()
        fault = loop.get_joint_fault_output_port()
        truth = np.zeros(2)
        for _ in range(3):  # phases that follow the model: believed
            truth = winding(truth)
            self._measure(loop, context, truth)
            step(loop, context)
            np.testing.assert_array_equal(fault.Eval(context), [0.0, 0.0])
        for tick in range(3):  # joint 0's phases now read 0
            np.testing.assert_array_equal(fault.Eval(context), [0.0, 0.0], f"tick {tick}")
            truth = winding(truth)
            self._measure(loop, context, [0.0, truth[1]])
            step(loop, context)
        np.testing.assert_array_equal(fault.Eval(context), [3.0, 0.0])
        self.assertNotEqual(loop.get_voltage_output_port().Eval(context)[0], 0.0)  # drives on
        # Sensorless, each tick's law reads the winding model stepped over the voltage the
        # last law commanded (not the 10 V the test's bridge input still says: the model
        # runs on the drive's own command), from the current the last law read.
        a, gain, ke, omega = self.A, (1.0 - self.A) / 0.5, 0.1, 10.0  # joint 0
        for tick in range(2):
            bundle = loop.get_bundle_output_port().Eval(context)
            used = loop.layout.get(bundle, "measured")[0]
            voltage = loop.layout.get(bundle, "voltage")[0]
            step(loop, context)
            read = loop.layout.get(loop.get_bundle_output_port().Eval(context), "measured")[0]
            self.assertAlmostEqual(read, a * used + gain * (voltage - ke * omega), places=12,
                                   msg=f"sensorless tick {tick}")

    def test_without_applied_voltage_the_phases_are_not_checked(self):
        loop, context = self._driven([0.0, 0.0], command=(0.0, 0.0))
        for _ in range(5):  # readings no model could explain, but nothing to compare with
            step(loop, context)
            self._measure(loop, context, [3.0, -3.0])
        np.testing.assert_array_equal(loop.get_joint_fault_output_port().Eval(context),
                                      [0.0, 0.0])

    def test_a_short_over_current_does_not_trip(self):
        loop, context = self._driven([6.5, 1.0])
        fault = loop.get_joint_fault_output_port()
        for _ in range(3):  # 3 ticks over, then back under: the count restarts
            step(loop, context)
        self._measure(loop, context, [1.0, 1.0])
        step(loop, context)
        self._measure(loop, context, [6.5, 1.0])
        for _ in range(3):
            np.testing.assert_array_equal(fault.Eval(context), [0.0, 0.0])
            step(loop, context)

    def _checked(self, motor_position, position, deflection, motor_velocity, velocity):
        """A loop with the sensor checks on, its sensors fixed (joint 0 and 1 alike)."""
        loop = self.make(sensor_check=True)
        context = loop.CreateDefaultContext()
        self._measure(loop, context, [0.5, 0.5])
        self._sense(loop, context, motor_position, position, deflection, motor_velocity,
                    velocity)
        fix(loop, context, current_command=pack(self.COMMAND, current_desired=[0.5, 0.5]))
        return loop, context

    @staticmethod
    def _sense(loop, context, motor_position, position, deflection, motor_velocity, velocity):
        fix(loop, context,
            encoder=ENCODER.pack(motor_position=motor_position, electrical_angle=[0.3, 1.0]),
            sensed=SENSED.pack(motor_velocity=motor_velocity, position=position,
                               velocity=velocity, spring_deflection=deflection))

    def test_consistent_sensors_pass_the_checks(self):
        # actuators(): gear 100 and 160; motor position = N (link + deflection).
        gear = np.array([100.0, 160.0])
        link, deflection, rate = np.array([0.2, -0.1]), np.array([1e-3, -2e-3]), 0.5
        loop, context = self._checked(gear * (link + deflection), link, deflection,
                                      gear * rate, [rate, rate])
        for _ in range(20):  # moving at 0.5 rad/s, the positions stepping T v each tick
            step(loop, context)
            link = link + T * rate
            self._sense(loop, context, gear * (link + deflection), link, deflection,
                        gear * rate, [rate, rate])
            np.testing.assert_array_equal(loop.get_joint_fault_output_port().Eval(context),
                                          [0.0, 0.0])

    def test_each_inconsistent_sensor_opens_the_bridge(self):
        """A stuck motor encoder (4: the motor speed says it turns), an encoder that
        disagrees with link + deflection (5), a link speed the link position does not follow
        (6): each over its tolerance for sensor_time (2 ticks) opens that bridge."""
        gear = np.array([100.0, 160.0])
        cases = {4: (True, 0.0, 0.0), 5: (False, 2e-3, 0.0), 6: (False, 0.0, 1.0)}
        for code, (stuck, deflection_error, speed_error) in cases.items():
            with self.subTest(code=code):
                link, rate = np.zeros(2), 0.5
                loop, context = self._checked(gear * link, link, np.zeros(2), gear * rate,
                                              [rate, rate])
                fault = loop.get_joint_fault_output_port()
                for tick in range(12):
                    step(loop, context)
                    link = link + T * rate
                    motor, deflection, velocity = gear * link, np.zeros(2), [rate, rate]
                    if tick >= 2:  # joint 0 goes wrong at tick 2
                        motor[0] = gear[0] * T * rate * 3 if stuck else motor[0]
                        deflection[0] = deflection_error
                        velocity[0] += speed_error
                    self._sense(loop, context, motor, link, deflection, gear * rate, velocity)
                    if fault.Eval(context)[0] != 0.0:
                        break
                np.testing.assert_array_equal(fault.Eval(context), [float(code), 0.0])
                np.testing.assert_array_equal(
                    loop.get_bridge_open_output_port().Eval(context), [1.0, 0.0])
                self.assertEqual(loop.get_voltage_output_port().Eval(context)[0], 0.0)

    def test_spring_torque_against_the_current_opens_the_bridge(self):
        """Joint 0's deflection says 50 N m while its 0.5 A imply 2.5 N m (k_t N i; at rest,
        no friction or inertia): off by more than 0.2 x k_t N current_limit (5 N m) once
        the 5 ms filter has crossed it, for torque_check_time (2 ms): fault 7; joint 1,
        consistent, drives on. The position checks agree (encoder = N (link +
        deflection)), so only the torque check sees it."""
        gear = np.array([100.0, 160.0])
        deflection = np.array([0.05, 0.5 * 0.1 * 160 * 0.5 / 4000.0])  # joint 1: k d = k_t N i
        link = np.zeros(2)
        loop, context = self._checked(gear * (link + deflection), link, deflection,
                                      np.zeros(2), np.zeros(2))
        fault = loop.get_joint_fault_output_port()
        ticks = 0
        while fault.Eval(context)[0] == 0.0 and ticks < 100:
            step(loop, context)
            ticks += 1
        np.testing.assert_array_equal(fault.Eval(context), [7.0, 0.0])
        decay = np.exp(-T / 0.005)
        crossing = int(np.ceil(np.log(1.0 - 5.0 / 47.5) / np.log(decay)))  # ticks
        # the output after k updates is the (k + 1)-th evaluation of the filter
        self.assertEqual(ticks + 1, crossing + round(0.002 / T) - 1)

    def test_a_wrong_commutation_angle_is_implausible_current_sensing(self):
        """Phases read at a wrong angle show a d-axis current the drive never commands: the
        current vector is off the model's, so the joint runs sensorless (3)."""
        loop, context, winding = self._primed()
        fault = loop.get_joint_fault_output_port()
        truth = np.zeros(2)
        for _ in range(3):
            truth = winding(truth)
            # joint 0's phases come from 0.8 rad, 0.5 rad off the encoder's 0.3
            i_a, i_b = phase_currents_from_q(truth, np.array([0.8, 1.0]))
            fix(loop, context, phase_currents=pack(self.PHASES, phase_current_a=i_a,
                                                   phase_current_b=i_b))
            step(loop, context)
        np.testing.assert_array_equal(fault.Eval(context), [3.0, 0.0])

    def test_one_update(self):
        a, gain = self.A, self.GAIN_FF
        self.assertAlmostEqual(gain[0], 5.254166, places=6)
        loop = self.make()
        context = loop.CreateDefaultContext()
        theta = np.array([0.3, 1.0])

        def measure(i_q):
            i_a, i_b = phase_currents_from_q(np.array(i_q), theta)
            fix(loop, context, phase_currents=pack(self.PHASES, phase_current_a=i_a,
                                                   phase_current_b=i_b))

        fix(loop, context, current_command=pack(self.COMMAND, current_desired=[1.0, 30.0]),
            encoder=pack(ENCODER, electrical_angle=theta),
            sensed=pack(SENSED, motor_velocity=[10.0, -20.0]))
        # The command the drives held before tick 0 (what the integral compares the
        # current with): joint 1's 9.9 A leaves a 12.9 A residual at tick 0.
        loop.set_initial_current(context, [0.8, 9.9])
        measure([0.8, -3.0])
        # Tick 0 (I = 0): R (i - a i_hat)/(1 - a) + k_e w + kp e, e = i - i_hat; joint 1
        # limited to 10 A.
        v0 = [gain[0] * (1.0 - a * 0.8) + 0.1 * 10 + 2.0 * 0.2,
              gain[1] * (10.0 + a * 3.0) + 0.05 * -20 + 1.0 * 13.0]
        self.assertAlmostEqual(v0[0], 2.850833, places=6)
        self.assertAlmostEqual(v0[1], 145.6083, places=4)
        np.testing.assert_allclose(loop.get_voltage_output_port().Eval(context),
                                   [v0[0], 48.0], atol=1e-9)
        np.testing.assert_array_equal(loop.get_voltage_saturated_output_port().Eval(context),
                                      [0.0, 1.0])
        np.testing.assert_array_equal(loop.get_current_limited_output_port().Eval(context),
                                      [0.0, 1.0])
        step(loop, context)
        # Tick 1: the integral steps with the residual the last held voltage left, the last
        # command minus this current: 0 on joint 0; joint 1's 12.9 A pushes the saturated
        # voltage further, so it is not integrated (anti-windup). I stays 0.
        measure([0.8, 9.9])
        v1 = [v0[0], gain[1] * (10.0 - a * 9.9) - 1.0 + 1.0 * 0.1]
        self.assertAlmostEqual(v1[1], 10.050833, places=6)
        np.testing.assert_allclose(loop.get_voltage_output_port().Eval(context), v1, atol=1e-9)
        np.testing.assert_array_equal(loop.get_voltage_saturated_output_port().Eval(context),
                                      [0.0, 0.0])
        step(loop, context)
        # Tick 2: tick 0's commands (1 A, 10 A limited) against tick 1's currents: I = T x
        # (0.2, 0.1).
        v2 = [v1[0] + 100.0 * T * 0.2, v1[1] + 50.0 * T * 0.1]
        self.assertAlmostEqual(v2[0], 2.854833, places=6)
        np.testing.assert_allclose(loop.get_voltage_output_port().Eval(context), v2, atol=1e-9)

    def test_without_feedforward_a_plain_pi(self):
        loop = self.make(electrical_feedforward=False)
        context = loop.CreateDefaultContext()
        i_a, i_b = phase_currents_from_q(np.array([0.8, 9.0]), np.zeros(2))
        fix(loop, context, current_command=pack(self.COMMAND, current_desired=[1.0, 30.0]),
            phase_currents=pack(self.PHASES, phase_current_a=i_a, phase_current_b=i_b),
            encoder=pack(ENCODER, electrical_angle=[0.0, 0.0]),
            sensed=pack(SENSED, motor_velocity=[10.0, -20.0]))
        loop.set_initial_current(context, [1.0, 10.0])  # the command held before tick 0
        # kp e + ki I only, e = i_cmd - i_hat.
        np.testing.assert_allclose(loop.get_voltage_output_port().Eval(context),
                                   [2.0 * 0.2, 1.0 * 1.0], atol=1e-12)
        step(loop, context)
        np.testing.assert_allclose(loop.get_voltage_output_port().Eval(context),
                                   [0.4 + 100.0 * T * 0.2, 1.0 + 50.0 * T * 1.0], atol=1e-12)

    def test_sensorless_predicts_the_current(self):
        a, gain = self.A, self.GAIN_FF
        g = 1.0 / gain  # (1 - a) / R
        cfg = CurrentLoopConfig(period=T, kp=5.0, ki=5.0, current_feedback=False)
        loop = CurrentLoop([cfg, cfg], actuators(), series_elastic=True)
        context = loop.CreateDefaultContext()
        fix(loop, context, current_command=pack(self.COMMAND, current_desired=[1.0, -10.0]),
            sensed=pack(SENSED, motor_velocity=[10.0, -20.0]))
        # Joint 0: deadbeat, then R i + k_e w. Joint 1 clips at -48 V for two ticks; the
        # prediction p <- a p + (1 - a)(v - k_e w)/R follows the clipped voltage.
        p1 = g[1] * (-48.0 + 1.0)
        p2 = a * p1 + g[1] * (-48.0 + 1.0)
        expected = [[gain[0] + 1.0, -48.0], [0.5 + 1.0, -48.0],
                    [0.5 + 1.0, gain[1] * (-10.0 - a * p2) - 1.0], [0.5 + 1.0, -10.0 - 1.0]]
        self.assertAlmostEqual(expected[2][1], -25.0756, places=4)
        saturated = [[0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]]
        for tick, (voltage, clipped) in enumerate(zip(expected, saturated, strict=True)):
            with self.subTest(tick=tick):
                # phase_currents and encoder unconnected: would raise if evaluated.
                np.testing.assert_allclose(loop.get_voltage_output_port().Eval(context),
                                           voltage, atol=1e-9)
                np.testing.assert_array_equal(
                    loop.get_voltage_saturated_output_port().Eval(context), clipped)
            step(loop, context)


if __name__ == "__main__":
    unittest.main()
