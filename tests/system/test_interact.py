"""The interact experiment (paper IV-C): the person's forearm, its servo, the tap, the
contact-force sensor, the tap rule, the config checks, and one short full run (built once)
whose metrics meet the targets of InteractParams and whose outputs are complete."""

import json
import math
import tempfile
import unittest
from pathlib import Path
from unittest import mock

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    CoulombFriction,
    DiscreteContactApproximation,
)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from r2_drake.experiments import interact
from r2_drake.experiments.interact import run
from r2_drake.experiments.interact_params import InteractParams
from r2_drake.experiments.tap_rule import TapRule, TapRuleParams
from r2_drake.io.mcap_log import read_messages
from r2_drake.io.meshcat_recording import animation_keyframes, sets_camera
from r2_drake.model.obstacle import ObstacleConfig, add_obstacle, schedule_trajectory
from r2_drake.plant.contact_force_sensor import ContactForceSensor
from r2_drake.plant.obstacle_servo import ObstacleServo
from r2_drake.plant.tap_force import TapForce
from r2_drake.station.config import load_station_config
from r2_drake.yaml_config import load_typed

STEP = 2e-4  # s, the station's plant step


def _obstacle_diagram(config: ObstacleConfig, *, wall_x: float | None = None):
    """The forearm alone (optionally facing a welded wall at x = wall_x), its schedule and
    servo; returns (diagram, plant, model, servo, sensor or None)."""
    from pydrake.systems.primitives import TrajectorySource

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=STEP)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    model = add_obstacle(plant, config)
    wall = None
    if wall_x is not None:
        instance = plant.AddModelInstance("wall")
        wall = plant.AddRigidBody("wall", instance, SpatialInertia.SolidBoxWithMass(
            1.0, 0.1, 1.0, 1.0))
        X = RigidTransform([wall_x + 0.05, 0.0, config.pose[2]])
        plant.WeldFrames(plant.world_frame(), wall.body_frame(), X)
        props = ProximityProperties()
        AddContactMaterial(dissipation=2.0, point_stiffness=2e5,
                           friction=CoulombFriction(0.5, 0.5), properties=props)
        plant.RegisterCollisionGeometry(wall, RigidTransform(), Box(0.1, 1.0, 1.0), "wall",
                                        props)
    plant.Finalize()
    source = builder.AddSystem(TrajectorySource(schedule_trajectory(config.schedule),
                                                output_derivative_order=1))
    servo = builder.AddSystem(ObstacleServo(plant, model.joint, stiffness=config.stiffness,
                                            damping_ratio=config.damping_ratio))
    builder.Connect(source.get_output_port(), servo.get_desired_state_input_port())
    builder.Connect(plant.get_state_output_port(), servo.get_state_input_port())
    builder.Connect(servo.get_generalized_force_output_port(),
                    plant.get_applied_generalized_force_input_port())
    sensor = None
    if wall is not None:
        sensor = builder.AddSystem(ContactForceSensor(plant, model.body, wall.model_instance()))
        builder.Connect(plant.get_contact_results_output_port(),
                        sensor.get_contact_results_input_port())
    return builder.Build(), plant, model, servo, sensor


class ObstacleTest(unittest.TestCase):
    def test_ports_and_sizes(self):
        diagram, plant, model, servo, _ = _obstacle_diagram(ObstacleConfig())
        self.assertEqual(servo.get_state_input_port().get_name(), "state")
        self.assertEqual(servo.get_desired_state_input_port().size(), 2)
        self.assertEqual(servo.get_generalized_force_output_port().get_name(),
                         "generalized_force")
        self.assertEqual(servo.get_generalized_force_output_port().size(),
                         plant.num_velocities())
        self.assertEqual(model.joint.type_name(), "prismatic")
        self.assertEqual(len(plant.GetCollisionGeometriesForBody(model.body)), 1)

    def test_servo_follows_the_schedule_against_gravity(self):
        # Vertical travel: gravity along the axis, compensated; in by 0.5 s, held after.
        config = ObstacleConfig(axis=[0.0, 0.0, 1.0],
                                schedule=[[0.0, 0.2], [0.5, 0.0]])
        diagram, plant, model, _, _ = _obstacle_diagram(config)
        simulator = Simulator(diagram)
        context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
        for t in (0.25, 0.8):
            simulator.AdvanceTo(t)
            s = model.joint.get_translation(context)
            self.assertAlmostEqual(s, config.position(t), delta=1e-3, msg=f"t = {t} s")
        self.assertAlmostEqual(model.joint.get_translation(context), 0.0, delta=1e-5)

    def test_contact_force_balances_the_servo_force(self):
        # The servo pushes the forearm 5 mm past a wall face: at rest the contact force on
        # the forearm equals minus the servo force (the static balance, independently of
        # the contact model), and points away from the wall (-x).
        config = ObstacleConfig(pose=[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], axis=[1.0, 0.0, 0.0],
                                schedule=[[0.0, -0.05], [0.3, 0.005]])
        diagram, plant, model, servo, sensor = _obstacle_diagram(
            config, wall_x=config.radius)
        simulator = Simulator(diagram)
        root = simulator.get_mutable_context()
        simulator.AdvanceTo(0.6)
        force = sensor.get_contact_force_output_port().Eval(sensor.GetMyContextFromRoot(root))
        push = servo.get_generalized_force_output_port().Eval(
            servo.GetMyContextFromRoot(root))[model.joint.velocity_start()]
        self.assertGreater(push, 10.0)
        self.assertAlmostEqual(force[0], -push, delta=0.01 * push)
        self.assertAlmostEqual(force[3], abs(force[0]), delta=0.01 * push)

    def test_tap_pulse_has_the_stated_impulse(self):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=STEP)
        model = add_obstacle(plant, ObstacleConfig())
        plant.Finalize()
        tap = builder.AddSystem(TapForce(model.body, [0, 0, 0], [0.0, 0.0, -20.0], 0.1))
        log = LogVectorOutput(tap.get_force_output_port(), builder, 1e-3)
        builder.Connect(tap.get_spatial_forces_output_port(),
                        plant.get_applied_spatial_force_input_port())
        diagram = builder.Build()
        simulator = Simulator(diagram)
        root = simulator.get_mutable_context()
        tap_context = tap.GetMyMutableContextFromRoot(root)
        simulator.AdvanceTo(0.05)
        with self.assertRaisesRegex(ValueError, "tap start"):
            tap.apply(tap_context, 0.01)  # in the past
        tap.apply(tap_context, 0.1)
        simulator.AdvanceTo(0.4)
        data = log.FindLog(root)
        f, t = data.data()[2], data.sample_times()
        self.assertEqual(np.count_nonzero(f[t < 0.1]), 0)
        self.assertEqual(np.count_nonzero(f[t > 0.2 + 1e-9]), 0)
        impulse = np.trapezoid(f, t)
        self.assertAlmostEqual(impulse, tap.impulse()[2], delta=1e-3)
        self.assertAlmostEqual(tap.impulse()[2], -2 * 20.0 * 0.1 / math.pi)


class TapRuleTest(unittest.TestCase):
    def _feed(self, rule, forces, t0=0.0, dt=0.02):
        return [t0 + k * dt for k, f in enumerate(forces) if rule.update(t0 + k * dt, f)]

    def test_fires_on_a_pulse_not_on_a_step_nor_when_unarmed(self):
        base = np.array([-60.0, 50.0, 0.0])
        pulse = [base] * 30 + [base + [0, 0, 20 * math.sin(math.pi * k / 5)] for k in
                               range(6)] + [base] * 20
        step = [base] * 30 + [base + [0, 8.0, 0]] * 30  # a contact of 8 N that ends
        rule = TapRule(TapRuleParams(), 0.02)
        self.assertEqual(self._feed(rule, pulse), [])  # not armed
        rule.arm()
        fired = self._feed(rule, pulse)
        self.assertEqual(len(fired), 1)
        self.assertTrue(0.6 < fired[0] < 0.9)
        self.assertGreater(rule.peak_impulse, 0.4)
        rule.arm()
        self.assertEqual(self._feed(rule, step), [])
        self.assertGreater(rule.peak_impulse, 0.4)  # the step's J is as large: rejected

    def test_a_non_finite_load_cell_is_a_sensor_fault_and_never_fires(self):
        """A NaN or infinite sample (a failed cell, e.g. a load_cell fault) disarms the rule
        for good: the pulse after it does not resume motion, nor does re-arming."""
        base = np.array([-60.0, 50.0, 0.0])
        pulse = [base] * 30 + [base + [0, 0, 20 * math.sin(math.pi * k / 5)] for k in
                               range(6)] + [base] * 20
        for bad in (np.nan, np.inf):
            with self.subTest(bad=bad):
                rule = TapRule(TapRuleParams(), 0.02)
                rule.arm()
                self.assertEqual(self._feed(rule, [base] * 5 + [base + [bad, 0, 0]]), [])
                self.assertAlmostEqual(rule.sensor_fault_at, 0.1)
                rule.arm()
                self.assertFalse(rule.armed)
                self.assertEqual(self._feed(rule, pulse, t0=0.12), [])

    def test_bad_params_name_the_field(self):
        with self.assertRaisesRegex(ValueError, "tap_rule.threshold"):
            TapRule(TapRuleParams(threshold=-1.0), 0.02)


class ConfigTest(unittest.TestCase):
    def test_interact_yaml_loads(self):
        config = load_station_config("interact.yaml")
        self.assertEqual(config.robot.variant, "no_hands")
        self.assertIsNotNone(config.obstacle)

    def test_bad_config_names_the_field(self):
        cases = {
            "obstacle: {radiuss: 0.04}": "radiuss",  # unknown key
            "obstacle: {radius: [0.04, 0.05]}": "radius",  # wrong type
            "robodyn_period: -0.02": "robodyn_period",  # negative rate
            "obstacle: {stiffness: -1.0}": "obstacle.stiffness",
            "obstacle: {tap: {duration: 0.0}}": "obstacle.tap.duration",
            "obstacle: {schedule: [[1.0, 0.0], [0.5, 0.1]]}": "obstacle.schedule",
        }
        from r2_drake.station.config import StationConfig
        for text, field in cases.items():
            with self.subTest(text), self.assertRaisesRegex(ValueError, field):
                load_typed(StationConfig, data=text).check()

    def test_bad_params_name_the_field(self):
        with self.assertRaisesRegex(ValueError, "end_time"):
            InteractParams(end_time=-1.0).check()
        with self.assertRaisesRegex(ValueError, "arm"):
            InteractParams(arm="r2/left_leg").check()


class InteractRunTest(unittest.TestCase):
    """One run of the default experiment (about 5 simulated seconds)."""

    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory()
        cls.out = Path(cls._tmp.name)
        cls.params = InteractParams()
        config = load_station_config("interact.yaml")
        # The metrics' harness gives the plant-step contact force record (a re-contact spike
        # lasts a few ms: the 50 Hz log misses it).
        with mock.patch.object(interact, "metrics", wraps=interact.metrics) as spy:
            cls.result = run(config=config, out=cls.out, params=cls.params)
        force = spy.call_args.args[0].series("truth_obstacle_contact_force")
        cls.force_t, cls.force = force.t, force.column("norm")
        cls.m = {k: v.value for k, v in cls.result.metrics.items()}

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def test_monitor_detects_and_replans_in_time(self):
        events = self.result.info["events"]
        self.assertTrue(any("replan" in e for e in events), events)
        self.assertLessEqual(self.m["detection_latency_s"], self.params.detection_latency_target)
        self.assertGreater(self.m["detection_latency_s"], 0.0)
        # The torque residual sees the touch a tick after it, before the error has grown.
        self.assertIn("torque residual", self.m["detected_by"])

    def test_force_on_the_person_falls(self):
        self.assertLessEqual(self.m["peak_contact_force_n"], self.params.peak_contact_force_target)
        self.assertLessEqual(self.m["quasi_static_peak_force_n"],
                             self.params.quasi_static_force_target)
        self.assertLessEqual(self.m["contact_force_after_release_n"],
                             self.params.release_force_fraction_target
                             * self.m["quasi_static_peak_force_n"])

    def test_force_falls_without_a_recontact_spike(self):
        """Paper III-A: the release gives "a smooth reduction in force on the obstacle". At
        the replan the hand is pressing (the first touch's force near its peak); from then
        on, for release_delay, the force never exceeds it (5 %: the record of the push
        fluctuates by a fraction of a newton; a re-contact impact of the hand is several
        times the push),
        and once the hand has come free any later touch is a brush, not an impact: below 5 %
        of the push (a 0.57 N brush of a 36 N push was measured; the old release hit back
        with 309 N)."""
        t, f = self.force_t, self.force
        t_replan = self.m["replan_s"]
        at_replan = float(np.interp(t_replan, t, f))
        window = (t >= t_replan) & (t <= t_replan + self.params.release_delay)
        self.assertGreater(at_replan, 10.0)  # it was pushing
        self.assertLessEqual(np.max(f[window]), 1.05 * at_replan)
        after = f[window]
        free = np.flatnonzero(after < self.params.contact_threshold)
        self.assertGreater(free.size, 0)  # the hand came free within release_delay
        self.assertLess(np.max(after[free[0]:]), 0.05 * at_replan)

    def test_tap_resumes_and_the_plan_completes(self):
        self.assertTrue(self.m["resumed"])
        self.assertTrue(self.m["completed"])
        self.assertGreater(self.result.script.resume_time, self.result.script.tap_time)

    def test_the_torque_limit_bounds_the_push(self):
        """The arm pushed on the person until its feedback torque met the limit: the limit,
        not the stiffness, is what bounds the force on a person (paper IV-C). (The ratio is
        the saturated feedback over the limit, so it cannot exceed 1.)"""
        self.assertGreater(self.m["max_feedback_torque_ratio"], 0.9)

    def test_outputs(self):
        files = self.result.files
        for kind in ("html", "mcap", "summary", "tracking_error", "feedback_torque", "gains",
                     "contact_force"):
            self.assertTrue(Path(files[kind]).stat().st_size > 0, kind)
        html = Path(files["html"]).read_text(encoding="utf-8", errors="replace")
        self.assertGreater(animation_keyframes(html), 100)  # the recorded run, not a still
        self.assertIn("<title>interact: ", html)  # names the experiment
        self.assertTrue(sets_camera(html))  # opens framed on the robot, not the default
        contents = read_messages(files["mcap"])
        self.assertTrue(contents.complete)
        topics = {m.topic for m in contents.messages}
        for topic in ("/joint_states", "/commands", "/torques", "/gains", "/motor_currents",
                      "/monitor", "/transforms", "/load_cells", "/contact_force", "/tap",
                      "/tap_rule", "/faults", "/contact_residual"):
            self.assertIn(topic, topics)
        summary = json.loads(files["summary"].read_text())
        self.assertEqual(summary["run"]["joint_faults"], {})  # the push tripped no drive
        # The 50 Hz log saw the contact, never above the 1 ms record's peak.
        forces = [m.data["force"][3] for m in contents.topic("/contact_force")]
        self.assertGreater(max(forces), self.params.contact_threshold)
        self.assertLessEqual(max(forces), self.m["peak_contact_force_n"] + 1e-9)


if __name__ == "__main__":
    unittest.main()
