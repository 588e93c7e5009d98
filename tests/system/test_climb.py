"""The climb (paper IV-A), short: the whole robot (climb.yaml, no_hands), one step of the right
leg onto handrail_1 under ARGOS.

Targets are the experiment's own (`ClimbParams.target_*`, the paper's < 1 cm grasp error)."""

import dataclasses
import tempfile
import unittest
from pathlib import Path

from r2_drake.experiments.climb import run as run_climb
from r2_drake.experiments.climb_params import ClimbParams, load_climb_params
from r2_drake.io.mcap_log import read_messages
from r2_drake.io.meshcat_recording import animation_keyframes, sets_camera
from r2_drake.io.summary import read_summary
from r2_drake.station import load_station_config

# The default's step, with shorter waits and a 20-frame camera calibration (1 s, not 2 s; the
# bias estimate's noise 1 mm / sqrt(20) = 0.22 mm per axis, not 0.16, from the camera's 1 mm
# frames: derived, not measured).
SHORT = ClimbParams(steps=1, startup_wait=0.5, lift_duration=0.8, reach_duration=4.0,
                    calibration_frames=20, calibration_wait=1.0,
                    servo_max_corrections=3, lower_duration=1.0, grasp_wait=0.4,
                    settle_duration=0.6, blend_wait=0.4)
CHANNELS = ("/joint_states", "/commands", "/torques", "/gains", "/motor_currents", "/monitor",
            "/transforms", "/load_cells", "/faults")


class TestShortClimb(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory()
        cls.out = Path(cls._tmp.name)
        cls.result = run_climb(params=SHORT, out=cls.out, end_time=30.0)
        cls.climb, cls.metrics = cls.result.script, cls.result.metrics

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def value(self, name):
        return self.metrics[name].value

    def test_one_step_completed_and_base_switched(self):
        self.assertEqual(self.result.message, "")
        self.assertEqual(self.value("steps_completed"), 1)
        self.assertEqual(self.value("base_switches"), 1)
        self.assertEqual(self.climb.base, "r2/right_leg/gripper/tip")
        self.assertEqual(self.climb.world.held(), {"r2/left_leg/gripper/tip": "handrail_0",
                                "r2/right_leg/gripper/tip": "handrail_1"})

    def test_metrics_against_targets(self):
        """Every target is met, the 1 mm grasp among them (the tip against the rail's grasp
        frame, by the plant's truth, when the jaws begin to close)."""
        (error,) = self.value("grasp_position_error_m")
        self.assertLessEqual(error, SHORT.target_grasp_error_m)
        grasp = self.metrics["max_grasp_position_error_m"]
        self.assertEqual(grasp.target, f"<= {SHORT.target_grasp_error_m:g}")
        self.assertAlmostEqual(self.value("robot_mass_kg"), 215.5, delta=0.1)  # the whole R2
        (reach,) = self.value("step_reach_m")
        self.assertGreater(reach, 0.5)  # hover beside handrail_0 to handrail_1, 0.6 m ahead
        self.assertLessEqual(self.value("max_torque_command_step_nm"),
                             SHORT.target_max_torque_step_nm)
        self.assertLessEqual(self.value("max_feedback_torque_ratio_first_s"),
                             SHORT.target_start_feedback_ratio)  # started at rest
        for name, metric in self.metrics.items():
            if metric.passed is not None:
                self.assertTrue(metric.passed, name)

    def test_outputs(self):
        summary = read_summary(self.out / "summary.json")
        # The file's verdict is its metrics': passed only if none missed its target.
        self.assertEqual(summary["passed"],
                         all(m.get("passed") is not False for m in summary["metrics"].values()))
        self.assertEqual(summary["passed"], self.result.passed)
        self.assertEqual(summary["metrics"]["steps_completed"]["value"], 1)
        self.assertEqual(summary["run"]["joint_faults"], {})  # no drive tripped
        contents = read_messages(self.out / "climb.mcap")
        self.assertTrue(contents.complete)
        for channel in CHANNELS:
            self.assertGreater(len(contents.topic(channel)), 10, channel)
        states = contents.topic("/joint_states")[-1].data
        self.assertEqual(len(states["name"]), 25)  # no_hands' series-elastic joints
        html = (self.out / "climb.html").read_text(encoding="utf-8")
        self.assertGreater(animation_keyframes(html), 100)
        self.assertIn("<title>climb: r2_climb", html)  # names the experiment
        self.assertTrue(sets_camera(html))  # opens framed on the robot, not the default
        for plot in ("tracking_error", "feedback_torque", "gains", "contact_force"):
            self.assertGreater((self.out / f"{plot}.png").stat().st_size, 1000, plot)


class TestBadInput(unittest.TestCase):
    def write(self, text: str) -> Path:
        self._tmp = tempfile.TemporaryDirectory()
        path = Path(self._tmp.name) / "bad.yaml"
        path.write_text(text)
        self.addCleanup(self._tmp.cleanup)
        return path

    def test_unknown_key_names_it(self):
        path = self.write("robot: {variant: legs, wheels: 4}\n")
        with self.assertRaisesRegex(ValueError, r"bad\.yaml.*wheels"):
            load_station_config(path)

    def test_wrong_type_names_the_field(self):
        path = self.write("robodyn_period: fast\n")
        with self.assertRaisesRegex(ValueError, r"robodyn_period = 'fast'"):
            load_station_config(path)

    def test_negative_rate_names_the_field(self):
        path = self.write("robodyn_period: -0.02\n")
        with self.assertRaisesRegex(ValueError, r"robodyn_period = -0\.02; must be finite and > 0"):
            load_station_config(path)

    def test_bad_climb_params(self):
        with self.assertRaisesRegex(ValueError, r"steps = 0; allowed >= 1"):
            load_climb_params(self.write("steps: 0\n"))
        with self.assertRaisesRegex(ValueError, r"steps = 4; allowed 1\.\.3 .*has 4"):
            run_climb(params=dataclasses.replace(SHORT, steps=4), out=Path(self._tmp.name),
                      end_time=1.0)
        config = load_station_config("climb_legs.yaml")
        far = dataclasses.replace(config, world=dataclasses.replace(
            config.world, handrails=[[0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.0, 0.0],
                                     [2.0, 0.0, 0.0, 0.0]]))
        with self.assertRaisesRegex(ValueError, r"world.handrails\[2\] \(handrail_2, its "
                                                r"grasp point at \[2.0, 0.0, 0.06\] m\): "
                                                r"r2/left_leg cannot reach it from handrail_1"):
            run_climb(params=dataclasses.replace(SHORT, steps=2), config=far,
                      out=Path(self._tmp.name), end_time=1.0)
        with self.assertRaisesRegex(ValueError, r"capture_radius = -0\.01; must be > 0"):
            run_climb(params=dataclasses.replace(SHORT, capture_radius=-0.01),
                      out=Path(self._tmp.name), end_time=1.0)


if __name__ == "__main__":
    unittest.main()
