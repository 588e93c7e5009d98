"""The joint bench: the stand against the full model, errors, the command, and the four
loops closed on a leg joint, an arm joint (series-elastic) and the neck (rigid).

The closed-loop benches run once per joint (setUpClass); the assertions are the bench's
acceptance figures: the targets of `diagrams/joint_bench.yaml` and, for what has none there,
the tolerances written in each test. They run on `BENCH`, the bench config with the runs
that outlast what they measure shortened (the command uses the full config).
"""

import dataclasses
import json
import tempfile
import unittest
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from r2_drake import cli
from r2_drake.joint_bench import measurements
from r2_drake.joint_bench.config import DEFAULT_JOINT_BENCH_FILE, load_joint_bench_config
from r2_drake.joint_bench.run import METRICS, run_joint_bench, summary_metrics
from r2_drake.joint_bench.stand import rest_angles, stand_joint
from r2_drake.model import add_r2
from r2_drake.model.actuation import load_actuation
from r2_drake.model.posture import set_link_angles
from r2_drake.multiloop import load_multiloop_gains
from r2_drake.plant.drive_index import actuator_names

ACTUATION = load_actuation()
CONFIG = load_joint_bench_config()
LEG, ARM, NECK = "r2/left_leg/joint3", "r2/left_arm/joint2", "r2/neck/joint0"
SHOULDER, WAIST = "r2/left_arm/joint1", "r2/waist/joint0"  # groups arm_shoulder, waist
# Simulated 8.3 s per series-elastic joint instead of 11 s, each run still longer than what
# it measures (figures of the full config on the leg / arm joint):
BENCH = dataclasses.replace(
    CONFIG,
    # 5-500 Hz: the torque bandwidth is 234 Hz on the leg (models/README.md, "Multi-Loop
    # gains"), about 90 Hz on the arm
    sweep_start=5.0, sweep_duration=0.6,
    stiffness_hold=1.0,  # the link settles (2 %) within 0.6 s, the last 0.1 s are averaged
    step_duration=0.7,  # the overshoot peaks 0.36 s after the step
    hardstop_duration=0.8,  # the link stops by 0.55 s (neck: 0.35 s)
    position_duration=0.5)  # neck: the step rises in 0.08 s


class StandTest(unittest.TestCase):
    """The one-joint stand reproduces the full model with every other joint locked."""

    def test_gravity_and_inertia_match_the_full_model(self):
        for name, variant in ((LEG, "legs"), (ARM, "no_hands")):
            stand = stand_joint(name, actuation=ACTUATION)
            plant = MultibodyPlant(0.0)
            add_r2(plant, variant=variant, actuation=ACTUATION)
            plant.Finalize()
            context = plant.CreateDefaultContext()
            others = rest_angles(plant)  # the stand's default posture
            spring = plant.GetJointByName(name + "/spring")
            a, b = stand.gravity_torque_coefficients(plant.gravity_field().gravity_vector())
            for angle in (stand.lower + 0.1, stand.start_angle(), stand.upper - 0.1):
                set_link_angles(plant, context, {**others, name: angle})
                tau_g = plant.CalcGravityGeneralizedForces(context)[spring.velocity_start()]
                self.assertAlmostEqual(a * np.cos(angle) + b * np.sin(angle), tau_g,
                                       delta=1e-9 * max(1.0, abs(tau_g)))
                mass_matrix = plant.CalcMassMatrix(context)
                self.assertAlmostEqual(stand.link_inertia, mass_matrix[
                    spring.velocity_start(), spring.velocity_start()], places=9)
            self.assertTrue(stand.series_elastic)
        self.assertFalse(stand_joint(NECK, actuation=ACTUATION).series_elastic)


class BenchErrorTest(unittest.TestCase):
    def test_unknown_joint(self):
        with self.assertRaisesRegex(ValueError, "not an actuated R2 joint"):
            run_joint_bench("r2/left_leg/joint7", config=CONFIG, tests=["latency"])

    def test_torque_test_needs_a_spring(self):
        for test in ("torque", "stiffness", "damping"):
            with self.assertRaisesRegex(ValueError, "has no series spring"):
                run_joint_bench(NECK, config=CONFIG, tests=[test])
        with self.assertRaisesRegex(ValueError, "series-elastic"):
            run_joint_bench(LEG, config=CONFIG, tests=["position"])
        with self.assertRaisesRegex(ValueError, "unknown"):
            run_joint_bench(LEG, config=CONFIG, tests=["bandwidth"])

    def test_command_writes_json_and_plots(self):
        with tempfile.TemporaryDirectory() as out:
            code = cli.main(["joint-bench", "--joint", NECK, "--out", out,
                             "--tests", "current,latency"])
            self.assertEqual(code, 0)
            data = json.loads((Path(out) / "joint_bench.json").read_text())
            for key in METRICS:
                self.assertIn(key, data)
            self.assertEqual(data["sample_to_voltage_ticks"], 1)
            self.assertIsNone(data["torque_bandwidth_hz"])
            self.assertIn("real_time_factor", data)  # a wall-clock figure: reported, not tested
            for test in ("current", "latency"):
                self.assertGreater((Path(out) / f"{test}.png").stat().st_size, 1000)
            self.assertEqual(cli.main(["joint-bench", "--joint", "r2/nope", "--out", out]), 2)

    def test_a_missed_target_makes_the_command_exit_1(self):
        # A rise-time target below one 5 kHz tick cannot be met: the run still writes its
        # files, summary.json says which target missed, and the exit status is 1.
        text = DEFAULT_JOINT_BENCH_FILE.read_text().replace(
            "current_rise_time: 0.001", "current_rise_time: 1.0e-6")
        with tempfile.TemporaryDirectory() as out:
            config = Path(out) / "bench.yaml"
            config.write_text(text)
            code = cli.main(["joint-bench", "--joint", NECK, "--out", out, "--tests", "current",
                             "--config", str(config)])
            summary = json.loads((Path(out) / "summary.json").read_text())
        self.assertEqual(code, 1)
        self.assertIs(summary["passed"], False)
        self.assertIs(summary["metrics"]["current_rise_time_s"]["passed"], False)
        self.assertIs(summary["metrics"]["current_overshoot_pct"]["passed"], True)


class SeriesElasticBench:
    """Mixin: the closed-loop acceptance figures of one series-elastic joint."""

    JOINT = None

    @classmethod
    def setUpClass(cls):
        cls.result = run_joint_bench(cls.JOINT, config=BENCH, actuation=ACTUATION)
        cls.m = cls.result.metrics

    def test_current_step_within_targets(self):
        targets = CONFIG.targets
        self.assertLessEqual(self.m["current_rise_time_s"], targets.current_rise_time)
        self.assertLessEqual(
            self.m["current_overshoot_pct"], targets.current_overshoot_pct,
            "CurrentLoop over-drives the first tick of a step: its feedforward must be the "
            "voltage that, held over one period, takes the RL winding to i_cmd")

    def test_friction_feedforward_removes_half_the_friction_error(self):
        m = self.m
        floor = m["velocity_rms_error_without_plant_friction"]
        # friction is measurable over the frictionless run (else the figure says nothing)
        self.assertGreater(m["friction_velocity_error_without_ff"], 0.2 * floor)
        for label in ("with", "without"):
            self.assertAlmostEqual(m[f"friction_velocity_error_{label}_ff"], np.sqrt(
                m[f"velocity_rms_error_{label}_friction_ff"] ** 2 - floor ** 2), places=12)
        ratio = m["friction_error_ratio"]
        self.assertLessEqual(ratio, CONFIG.targets.friction_error_ratio)
        summary = summary_metrics(self.result)  # what summary.json reports
        self.assertIs(summary["friction_error_ratio"].passed, True)
        self.assertEqual(summary["friction_error_ratio"].target, "<= 0.5")
        self.assertIsInstance(summary["friction_feedforward_error_ratio"], float)  # no target

    def test_stiffness_and_damping_ratio(self):
        self.assertLessEqual(self.m["stiffness_error_pct"], 2.0)
        self.assertLessEqual(self.m["damping_ratio_error_pct"], 10.0)

    def test_torque_bandwidth_is_measured(self):
        self.assertTrue(self.m["torque_bandwidth_reached"])
        self.assertGreater(self.m["torque_bandwidth_hz"], BENCH.sweep_start)

    def test_feedback_torque_never_above_its_limit(self):
        ratio = self.m["max_feedback_torque_ratio"]
        self.assertLessEqual(ratio, 1.0 + 1e-12)
        self.assertGreater(ratio, 0.99)  # the run did push into the limit

    def test_hardstop_holds(self):
        self.assertEqual(self.m["hardstop_overshoot_rad"], 0.0)
        self.assertLess(self.m["hardstop_stop_distance_rad"], 0.1)  # it was driven there

    def test_four_loop_latency_is_one_tick(self):
        self.assertEqual(self.m["sample_to_voltage_ticks"], 1)


class LegJointBenchTest(SeriesElasticBench, unittest.TestCase):
    JOINT = LEG

    def test_command_exits_0_with_its_targets_met(self):
        with tempfile.TemporaryDirectory() as out:
            code = cli.main(["joint-bench", "--joint", LEG, "--out", out,
                             "--tests", "current,velocity"])
            summary = json.loads((Path(out) / "summary.json").read_text())
        self.assertEqual(code, 0)
        self.assertIs(summary["metrics"]["friction_error_ratio"]["passed"], True)
        self.assertNotIn("passed", summary["metrics"]["friction_feedforward_error_ratio"])


class ArmJointBenchTest(SeriesElasticBench, unittest.TestCase):
    JOINT = ARM


class StartAtRestTest(unittest.TestCase):
    """A test starts at the joint's static equilibrium under gravity, so the friction
    feedforward is what the velocity test measures, on every series-elastic group (the
    shoulder and the waist included: their link inertia loads the motor through the spring
    more than its friction; without it, a -25 rad/s start jolt made friction ff look useless
    on the shoulder, 0.39 vs 0.40 rad/s)."""

    def test_friction_feedforward_halves_the_velocity_error_on_every_group(self):
        for joint in (SHOULDER, WAIST):
            m = run_joint_bench(joint, config=BENCH, actuation=ACTUATION,
                                tests=["velocity", "current"]).metrics
            self.assertLessEqual(m["friction_error_ratio"], CONFIG.targets.friction_error_ratio,
                                 joint)
            # The step's own sample excluded: the sensorless loop's real error (14 % with it).
            self.assertLess(m["current_sensorless_rms_error_pct"], 1.0, joint)

    def test_loaded_joint_holds_still_from_the_first_tick(self):
        bench = measurements.Bench(
            stand=stand_joint(SHOULDER, actuation=ACTUATION), gains=load_multiloop_gains(
                ).for_groups(["arm_shoulder"])[0], actuation=ACTUATION, config=BENCH)
        angle = bench.stand.start_angle()
        self.assertGreater(abs(bench.stand.gravity_torque(angle, bench.gravity)), 60.0)  # N m
        signals = measurements._hold_signals(bench, angle, BENCH.hold_damping_ratio)
        record = bench.diagram("impedance", signals, log=("feedback_torque",)).run(0.2)
        self.assertLess(np.max(np.abs(record["feedback_torque"])),
                        0.01 * bench.stand.group.torque_limit)
        # The motor's speed jitter (0.15 rad/s rms, the torque loop on the quantised spring
        # deflection) is the same from the first tick on; before, the start was -25 rad/s.
        speed = np.abs(bench.stand.group.gear_ratio * record["state"][:, 2])
        start, later = speed[record.time < 0.05], speed[record.time >= 0.1]
        self.assertLess(np.max(start), 1.0)  # rad/s
        self.assertLessEqual(np.max(start), 1.5 * np.max(later))
        velocity = bench.diagram("velocity", {"motor_velocity_desired": np.zeros(1),
                                              "motor_acceleration_desired": np.zeros(1)})
        speed = bench.stand.group.gear_ratio * velocity.run(0.2)["state"][:, 2]
        self.assertLess(np.max(np.abs(speed)), 0.1)  # rad/s: sensor noise 0.02 rad/s

    def test_every_actuated_joint_builds_its_stand(self):
        plant = MultibodyPlant(0.0)
        add_r2(plant, variant="full", actuation=ACTUATION)
        plant.Finalize()
        names = actuator_names(plant)
        self.assertEqual(len(names), 58)
        gains, step = load_multiloop_gains(), BENCH.plant.electrics.period
        for name in names:
            result = run_joint_bench(name, config=BENCH, actuation=ACTUATION,
                                     tests=["latency"])
            # A drive at the plant's rate reacts at the next tick; a slower one (the 500 Hz
            # wrists and fingers) at its next sample: the test's disturbance, applied at a
            # sample instant, acts after that sample, so a whole period later.
            period = gains.for_groups([result.group])[0].current.period
            expected = 1 + (0 if np.isclose(period, step) else round(period / step))
            self.assertEqual(result.metrics["sample_to_voltage_ticks"], expected, name)


class RigidJointBenchTest(unittest.TestCase):
    """Paper II-C: position -> velocity -> current on a joint without a spring."""

    @classmethod
    def setUpClass(cls):
        cls.m = run_joint_bench(NECK, config=BENCH, actuation=ACTUATION,
                                tests=["position", "limits", "latency"]).metrics

    def test_tracks_a_position_step(self):
        self.assertLess(self.m["position_step_final_error_rad"], 1e-3)
        self.assertLess(self.m["position_step_overshoot_pct"], 5.0)
        self.assertLess(self.m["position_step_rise_time_s"], 0.3)

    def test_hardstop_and_latency(self):
        self.assertEqual(self.m["hardstop_overshoot_rad"], 0.0)
        self.assertLess(self.m["hardstop_stop_distance_rad"], 0.1)
        self.assertIsNone(self.m["max_feedback_torque_ratio"])
        self.assertEqual(self.m["sample_to_voltage_ticks"], 1)


if __name__ == "__main__":
    unittest.main()
