"""Each Multi-Loop loop on its own: ports, one update with FixValue, limits, interpolation.

Inputs are built with the layouts' `pack` (`r2_drake/layout.py`); the fields a
test does not set are NaN, so a loop reading a field it should not turns its outputs NaN."""

import unittest

import numpy as np

from r2_drake import layout
from r2_drake.model.actuation import load_actuation
from r2_drake.multiloop import (
    ActuatorModel,
    CurrentLoop,
    ImpedanceLoop,
    PositionLoop,
    TorqueLoop,
    VelocityLoop,
    load_multiloop_gains,
)
from r2_drake.multiloop.config import (
    CurrentLoopConfig,
    ImpedanceLoopConfig,
    PositionLoopConfig,
    TorqueLoopConfig,
    VelocityLoopConfig,
)
from r2_drake.multiloop.phase_currents import phase_currents_from_q, q_current_from_phases
from tests.unit.multiloop_fixtures import ENCODER, SENSED, N, T, actuators, fix, pack, ports, step


class PhaseCurrentsTest(unittest.TestCase):
    def test_convention_and_round_trip(self):
        i_a, i_b = phase_currents_from_q(2.0, 0.0)
        self.assertAlmostEqual(i_a, 0.0, places=12)  # i_a = -i_q sin(theta_e)
        self.assertAlmostEqual(i_b, 2.0 * np.sqrt(3.0) / 2.0, places=12)
        rng = np.random.default_rng(0)
        i_q, theta = rng.normal(size=50), rng.uniform(-10, 10, size=50)
        i_a, i_b = phase_currents_from_q(i_q, theta, i_d=rng.normal(size=50))
        np.testing.assert_allclose(q_current_from_phases(i_a, i_b, theta), i_q, atol=1e-12)


class VelocityLoopTest(unittest.TestCase):
    def make(self, series_elastic, **config):
        """The loop, and the layouts of its velocity_command and sensed inputs (the
        TorqueLoop's bundle and 4n signals, or the PositionLoop's and 3n)."""
        cfg = VelocityLoopConfig(period=T, kp=0.01, ki=2.0, coulomb_smoothing_velocity=1.0,
                                 hardstop_deceleration=5.0, hardstop_margin=0.02, **config)
        return (VelocityLoop([cfg, cfg], actuators(), series_elastic=series_elastic),
                layout.velocity_command(N, series_elastic), layout.sensed(N, series_elastic))

    def test_ports(self):
        loop, _, _ = self.make(series_elastic=True)
        inputs, outputs = ports(loop)
        self.assertEqual(inputs, {"velocity_command": 8, "encoder": 6, "sensed": 8})
        self.assertEqual(outputs, {"bundle": 8, "current_desired": 2, "velocity_limited": 2,
                                   "hardstop_active": 2})
        self.assertEqual(loop.layout, layout.velocity(N))
        rigid, _, _ = self.make(series_elastic=False)
        self.assertEqual(ports(rigid)[0], {"velocity_command": 19, "encoder": 6, "sensed": 6})

    def test_one_update_speed_limit_and_hardstop(self):
        for series_elastic in (True, False):
            with self.subTest(series_elastic=series_elastic):
                self.check_one_update_speed_limit_and_hardstop(series_elastic)

    def check_one_update_speed_limit_and_hardstop(self, series_elastic):
        loop, command, sensed = self.make(series_elastic)
        context = loop.CreateDefaultContext()
        # Joint 0 free: w_des 50 rad/s. Joint 1 at 0.48 rad = 0.5 - margin - 0 ... 0.005 rad
        # room: w_up = 160 sqrt(2 * 5 * 0.005) = 35.78 rad/s < w_des = 150 (speed limit 160).
        fix(loop, context,
            velocity_command=pack(command, motor_velocity_desired=[50.0, 150.0],
                                  motor_acceleration_desired=[1000.0, 1000.0]),
            encoder=pack(ENCODER, motor_position=[0.0, 160.0 * 0.475]),
            sensed=pack(sensed, motor_velocity=[40.0, 30.0]))
        w_up = 160.0 * np.sqrt(2 * 5.0 * 0.005)
        tau0 = 0.01 * 10.0 + 0.01 * np.tanh(50.0) + 1e-4 * 50.0 + 1e-5 * 1000.0
        tau1 = 0.01 * (w_up - 30.0) + 0.02 * np.tanh(w_up) + 2e-4 * w_up  # alpha zeroed
        current = loop.get_current_desired_output_port().Eval(context)
        np.testing.assert_allclose(current, [tau0 / 0.05, tau1 / 0.1], rtol=1e-12)
        np.testing.assert_array_equal(loop.get_hardstop_active_output_port().Eval(context),
                                      [0.0, 1.0])
        step(loop, context)
        tau0 += 2.0 * T * 10.0
        self.assertAlmostEqual(loop.get_current_desired_output_port().Eval(context)[0],
                               tau0 / 0.05, places=12)
        fix(loop, context,  # limits 200, 160 rad/s
            velocity_command=pack(command, motor_velocity_desired=[250.0, -150.0],
                                  motor_acceleration_desired=[1000.0, 1000.0]))
        np.testing.assert_array_equal(loop.get_velocity_limited_output_port().Eval(context),
                                      [1.0, 0.0])

    def test_hardstop_zero_at_limit(self):
        for series_elastic in (True, False):
            with self.subTest(series_elastic=series_elastic):
                loop, command, sensed = self.make(series_elastic, friction_feedforward=False)
                context = loop.CreateDefaultContext()
                fix(loop, context,
                    velocity_command=pack(command, motor_velocity_desired=[10.0, 10.0],
                                          motor_acceleration_desired=[0.0, 0.0]),
                    encoder=pack(ENCODER, motor_position=[100.0 * 0.99, 0.0]),
                    sensed=pack(sensed, motor_velocity=[0.0, 10.0]))
                current = loop.get_current_desired_output_port().Eval(context)
                self.assertEqual(current[0], 0.0)  # past upper - margin: only moving away
                self.assertEqual(current[1], 0.0)  # on target, no friction feedforward


class TorqueLoopTest(unittest.TestCase):
    def test_ports_and_one_update(self):
        cfg = TorqueLoopConfig(period=T, kp=50.0, ki=400.0)
        loop = TorqueLoop([cfg, cfg], actuators())
        inputs, outputs = ports(loop)
        self.assertEqual(inputs, {"torque_command": 25, "sensed": 8})
        self.assertEqual(outputs, {"bundle": 8, "motor_velocity_desired": 2,
                                   "motor_acceleration_desired": 2, "torque_measured": 2})
        self.assertEqual(loop.layout, layout.torque(N))
        command = layout.impedance(N)  # the ImpedanceLoop's bundle
        context = loop.CreateDefaultContext()
        fix(loop, context,
            torque_command=pack(command, torque_desired=[10.0, -20.0],
                                acceleration_desired=[1.0, 2.0]),
            sensed=pack(SENSED, spring_deflection=[0.008, -0.004], velocity=[0.5, -0.1]))
        np.testing.assert_allclose(loop.get_torque_measured_output_port().Eval(context),
                                   [8.0, -16.0])
        np.testing.assert_allclose(
            loop.get_motor_acceleration_desired_output_port().Eval(context), [100.0, 320.0])
        step(loop, context)  # now d tau_des/dt = 0, I = T e
        expected = [100.0 * (0.5 + (50.0 * 2.0 + 400.0 * T * 2.0) / 1000.0),
                    160.0 * (-0.1 + (50.0 * -4.0 + 400.0 * T * -4.0) / 4000.0)]
        np.testing.assert_allclose(
            loop.get_motor_velocity_desired_output_port().Eval(context), expected, rtol=1e-12)
        fix(loop, context,  # rate feedforward (1 N m in one T)
            torque_command=pack(command, torque_desired=[11.0, -20.0],
                                acceleration_desired=[1.0, 2.0]))
        self.assertAlmostEqual(
            loop.get_motor_velocity_desired_output_port().Eval(context)[0],
            100.0 * (0.5 + (1.0 / T + 50.0 * 3.0 + 400.0 * T * 2.0) / 1000.0), places=9)

    def test_needs_springs(self):
        with self.assertRaisesRegex(ValueError, "spring_stiffness"):
            TorqueLoop([TorqueLoopConfig()] * 2, actuators(spring_stiffness=[1.0, 0.0]))


class ImpedanceLoopTest(unittest.TestCase):
    def make(self, n=2, deceleration=None, **config):
        cfg = ImpedanceLoopConfig(period=T, filter_time_constant=0.0, **config)
        loop = ImpedanceLoop([cfg] * n, deceleration)
        context = loop.CreateDefaultContext()
        fix(loop, context,
            sensed=pack(layout.sensed(n, True), position=np.zeros(n), velocity=np.zeros(n)),
            desired_state=np.zeros(2 * n),
            dynamics=pack(layout.dynamics(n), stiffness=np.full(n, 100.0),
                          damping=np.full(n, 5.0), torque_limit=np.full(n, 10.0),
                          torque_feedforward=np.full(n, 1.0), gravity_torque=np.full(n, 2.0)))
        return loop, context

    def test_ports(self):
        loop, _ = self.make(n=3)
        inputs, outputs = ports(loop)
        self.assertEqual(inputs, {"sensed": 12, "desired_state": 6, "dynamics": 15})
        self.assertEqual(outputs, {"bundle": 36, "torque_desired": 3, "acceleration_desired": 3,
                                   "feedback_torque": 3, "feedback_saturated": 3,
                                   "command_stale": 3})
        self.assertEqual(loop.layout, layout.impedance(3))

    def test_one_update_limit_and_filter(self):
        loop, context = self.make()
        fix(loop, context, desired_state=[0.05, 0.3, 0.0, 0.0],
            sensed=pack(SENSED, position=[0.0, 0.0], velocity=[0.2, 0.0]))
        # joint 0: 100 * 0.05 - 5 * 0.2 = 4; joint 1: 100 * 0.3 = 30 -> limited to 10.
        np.testing.assert_allclose(loop.get_feedback_torque_output_port().Eval(context),
                                   [4.0, 10.0])
        np.testing.assert_allclose(loop.get_torque_desired_output_port().Eval(context),
                                   [7.0, 13.0])
        np.testing.assert_array_equal(loop.get_feedback_saturated_output_port().Eval(context),
                                      [0.0, 1.0])
        smooth = ImpedanceLoop([ImpedanceLoopConfig(period=T, filter_time_constant=3 * T)])
        c2 = smooth.CreateDefaultContext()
        fix(smooth, c2, sensed=pack(layout.sensed(1, True), position=[0.0], velocity=[0.0]),
            desired_state=[0.05, 0.0],
            dynamics=pack(layout.dynamics(1), stiffness=[100.0], damping=[0.0],
                          torque_limit=[10.0], torque_feedforward=[1.0], gravity_torque=[3.0]))
        self.assertAlmostEqual(smooth.get_torque_desired_output_port().Eval(c2)[0], 9.0 / 4)
        step(smooth, c2)  # tau = 9/4 + (9 - 9/4) / 4
        self.assertAlmostEqual(smooth.get_torque_desired_output_port().Eval(c2)[0],
                               9.0 / 4 + 6.75 / 4)

    def test_feedback_never_above_limit(self):
        loop, context = self.make(n=25, ki=50.0, integrator_enabled=True)
        sensed, dynamics = layout.sensed(25, True), layout.dynamics(25)
        rng = np.random.default_rng(7)
        integral = np.zeros(25)  # I += T e each tick, except while winding up (docstring)
        for _ in range(200):
            limit = rng.uniform(0.0, 50.0, 25)
            q, qdot, desired = rng.normal(0, 1, 25), rng.normal(0, 3, 25), rng.normal(0, 1, 50)
            k, d = rng.uniform(0, 2000, 25), rng.uniform(0, 50, 25)
            fix(loop, context, sensed=pack(sensed, position=q, velocity=qdot),
                desired_state=desired,
                dynamics=pack(dynamics, stiffness=k, damping=d, torque_limit=limit,
                              torque_feedforward=rng.normal(0, 20, 25),
                              gravity_torque=rng.normal(0, 20, 25)))
            e, de = desired[:25] - q, desired[25:] - qdot
            unclipped = k * e + d * de + 50.0 * integral
            feedback = loop.get_feedback_torque_output_port().Eval(context)
            np.testing.assert_allclose(feedback, np.clip(unclipped, -limit, limit),
                                       rtol=1e-12, atol=1e-9)
            saturated = np.abs(unclipped) > limit
            np.testing.assert_array_equal(
                loop.get_feedback_saturated_output_port().Eval(context), saturated)
            integral += np.where(saturated & (e * unclipped > 0.0), 0.0, T * e)
            step(loop, context)

    def test_integrator_switch(self):
        results = {}
        for enabled in (False, True):
            loop, context = self.make(n=1, ki=40.0, integrator_enabled=enabled)
            fix(loop, context, desired_state=[0.01, 0.0])
            step(loop, context)
            step(loop, context)
            results[enabled] = loop.get_feedback_torque_output_port().Eval(context)[0]
        self.assertAlmostEqual(results[False], 1.0)
        self.assertAlmostEqual(results[True], 1.0 + 40.0 * 2 * T * 0.01)

    def test_breadcrumb_extrapolation(self):
        loop, context = self.make(n=1, max_extrapolation=0.04)
        fix(loop, context,
            dynamics=pack(layout.dynamics(1), stiffness=[1.0], damping=[0.0],
                          torque_limit=[1e9], torque_feedforward=[0.0], gravity_torque=[0.0]),
            desired_state=[1.0, 2.0])
        tau = loop.get_feedback_torque_output_port()

        def at(t):
            context.SetTime(t)
            value = tau.Eval(context)[0]
            step(loop, context)
            return value

        self.assertAlmostEqual(at(0.0), 1.0)
        self.assertAlmostEqual(at(0.01), 1.02)  # q + v dt (one crumb: no acceleration yet)
        fix(loop, context, desired_state=[1.05, 3.0])
        self.assertAlmostEqual(at(0.02), 1.05)
        a = (3.0 - 2.0) / 0.02
        self.assertAlmostEqual(loop.get_acceleration_desired_output_port().Eval(context)[0], a)
        self.assertAlmostEqual(at(0.03), 1.05 + 3.0 * 0.01 + 0.5 * a * 0.01**2)
        self.assertEqual(loop.get_command_stale_output_port().Eval(context)[0], 0.0)
        # Lost at age 0.04 s (t = 0.06): from there the reference brakes at the default
        # 5 rad/s^2 from v_L = 3 + a 0.04 = 5 rad/s.
        q_lost, v_lost, s = 1.05 + 3.0 * 0.04 + 0.5 * a * 0.04**2, 3.0 + a * 0.04, 0.04
        self.assertAlmostEqual(at(0.1), q_lost + v_lost * s - 0.5 * 5.0 * s**2)
        self.assertEqual(loop.get_command_stale_output_port().Eval(context)[0], 1.0)
        self.assertAlmostEqual(loop.get_acceleration_desired_output_port().Eval(context)[0],
                               -5.0)

    def test_a_joint_whose_crumbs_stop_brakes_to_rest(self):
        """The command watchdog: joint 0's crumbs stop (its link lost, or corrupted: NaN)
        while joint 1's keep arriving; joint 0 extrapolates its last crumb for
        max_extrapolation, then (flagged stale) its reference brakes at its deceleration
        (40 rad/s^2: from 2 rad/s to rest in 0.05 s) and is held where it stopped; joint 1
        follows its crumbs."""
        for lost in ([1.04, 2.0], [np.nan, np.nan]):
            with self.subTest(lost=lost):
                loop, context = self.make(2, [40.0, 5.0], max_extrapolation=0.04)
                fix(loop, context, dynamics=pack(
                    layout.dynamics(2), stiffness=[1.0, 1.0], damping=[0.0, 0.0],
                    torque_limit=[1e9, 1e9], torque_feedforward=[0.0, 0.0],
                    gravity_torque=[0.0, 0.0]))
                tau = loop.get_feedback_torque_output_port()
                stale = loop.get_command_stale_output_port()
                for k, t in enumerate((0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14)):
                    q_0 = [1.0, 1.04][k] if k < 2 else lost[0]
                    fix(loop, context, desired_state=[q_0, 1.0 + 0.02 * k,
                                                      2.0 if k < 2 else lost[1], 1.0])
                    context.SetTime(t)
                    held = k >= 4  # joint 0's last crumb (t = 0.02) is over 0.04 s old
                    braking = min(max(t - 0.06, 0.0), 0.05)  # s since the loss, to rest
                    expected_0 = 1.04 + 2.0 * min(t - 0.02, 0.04) + 2.0 * braking \
                        - 0.5 * 40.0 * braking**2 if k >= 1 else 1.0
                    np.testing.assert_allclose(tau.Eval(context), [expected_0, 1.0 + 0.02 * k],
                                               atol=1e-12, err_msg=f"t = {t}")
                    np.testing.assert_array_equal(stale.Eval(context), [float(held), 0.0])
                    step(loop, context)

    def test_a_corrupted_dynamics_packet_keeps_the_last_one(self):
        """A joint's dynamics with a NaN field (a corrupted packet on its command link) is
        taken as none: the law runs on the last finite packet; the other joint on its own."""
        loop, context = self.make(n=2)
        feedback = loop.get_feedback_torque_output_port()
        fix(loop, context, desired_state=[0.01, 0.02, 0.0, 0.0])
        before = feedback.Eval(context).copy()
        step(loop, context)
        corrupted = pack(layout.dynamics(2), stiffness=[np.nan, 300.0], damping=[5.0, 5.0],
                         torque_limit=[10.0, 10.0], torque_feedforward=[1.0, 1.0],
                         gravity_torque=[2.0, 2.0])
        fix(loop, context, dynamics=corrupted)
        np.testing.assert_allclose(feedback.Eval(context), [before[0], 300.0 * 0.02])

    def test_a_finished_move_holds_its_target(self):
        """The move's last crumb is at rest (v_cmd = 0): the reference stays on it, with no
        extrapolated deceleration and no stale flag, however long RoboDyn holds."""
        loop, context = self.make(n=1, max_extrapolation=0.04)
        fix(loop, context,
            dynamics=pack(layout.dynamics(1), stiffness=[1.0], damping=[0.0],
                          torque_limit=[1e9], torque_feedforward=[0.0], gravity_torque=[0.0]),
            desired_state=[0.98, 0.5])
        tau = loop.get_feedback_torque_output_port()
        stale = loop.get_command_stale_output_port()
        for t in (0.0, 0.01):
            context.SetTime(t)
            step(loop, context)
        fix(loop, context, desired_state=[1.0, 0.0])  # decelerated onto the target
        for t in (0.02, 0.03, 0.1, 1.0):
            context.SetTime(t)
            self.assertEqual(tau.Eval(context)[0], 1.0, t)  # k (q_ref - 0) with q_ref = 1
            self.assertEqual(stale.Eval(context)[0], 0.0, t)
            self.assertEqual(loop.get_acceleration_desired_output_port().Eval(context)[0], 0.0)
            step(loop, context)


class PositionLoopTest(unittest.TestCase):
    def test_ports_and_one_update(self):
        cfg = PositionLoopConfig(period=0.002, kp=20.0, ki=10.0)
        loop = PositionLoop([cfg, cfg], actuators())
        inputs, outputs = ports(loop)
        self.assertEqual(inputs, {"sensed": 6, "desired_state": 4})
        self.assertEqual(outputs, {"bundle": 19, "motor_velocity_desired": 2,
                                   "motor_acceleration_desired": 2, "command_stale": 2})
        self.assertEqual(loop.layout, layout.position(N))
        context = loop.CreateDefaultContext()
        fix(loop, context, sensed=pack(layout.sensed(N, False), position=[0.1, -0.2]),
            desired_state=[0.2, -0.2, 0.5, 0.0])
        np.testing.assert_allclose(loop.get_motor_velocity_desired_output_port().Eval(context),
                                   [100.0 * (0.5 + 2.0), 0.0])
        step(loop, context)
        context.SetTime(0.002)
        np.testing.assert_allclose(
            loop.get_motor_velocity_desired_output_port().Eval(context),
            [100.0 * (0.5 + 20.0 * (0.101 - 0.1 + 0.1) + 10.0 * 0.002 * 0.1), 0.0])


class ConfigTest(unittest.TestCase):
    def test_gains_file(self):
        gains = load_multiloop_gains()
        for group in ("leg", "waist", "arm_shoulder", "arm_elbow"):
            g = getattr(gains, group)
            self.assertEqual({g.impedance.period, g.torque.period, g.velocity.period,
                              g.current.period}, {0.0002}, group)  # 5 kHz on the driver
        for group, period in (("neck", 0.0002), ("gripper", 0.0002), ("wrist", 0.002),
                              ("finger", 0.002)):
            g = getattr(gains, group)
            self.assertEqual({g.position.period, g.velocity.period, g.current.period},
                             {period}, group)
        with self.assertRaisesRegex(ValueError, "joint group 'elbow' unknown"):
            gains.for_groups(["leg", "elbow"])

    def test_loops_build_from_model_actuation(self):
        actuation = load_actuation()
        groups = ["leg"] * 14 + ["waist"] + (["arm_shoulder"] * 2 + ["arm_elbow"] * 3) * 2
        model = ActuatorModel.from_groups([actuation.groups[g] for g in groups],
                                          position_lower=[-1.0] * 25, position_upper=[1.0] * 25)
        self.assertEqual(model.size, 25)
        self.assertEqual(model.spring_stiffness[0], actuation.groups["leg"].spring_stiffness)
        gains = load_multiloop_gains().for_groups(groups)
        loop = TorqueLoop([g.torque for g in gains], model)
        self.assertEqual(loop.get_torque_command_input_port().size(), layout.impedance(25).size)
        self.assertEqual(loop.get_sensed_input_port().size(), 4 * 25)

    def test_bad_arguments(self):
        with self.assertRaisesRegex(ValueError, "period"):
            CurrentLoop([CurrentLoopConfig(period=T), CurrentLoopConfig(period=0.002)],
                        actuators(), series_elastic=True)
        with self.assertRaisesRegex(ValueError, "ActuatorModel.resistance"):
            actuators(resistance=[0.5])
        with self.assertRaisesRegex(ValueError, "kp"):
            VelocityLoop([VelocityLoopConfig(kp=-1.0)] * 2, actuators(), series_elastic=True)


if __name__ == "__main__":
    unittest.main()
