"""Checks at load: a bad value in a station YAML is refused when the file is loaded, naming the
file and the dotted field a user writes; the command line reports such a refusal (and an
unwritable --out) in one line with exit status 2, and lets any other error through."""

import contextlib
import io
import tempfile
import unittest
from pathlib import Path
from unittest import mock

from r2_drake import cli
from r2_drake.errors import ConfigError
from r2_drake.model.world import WorldConfig
from r2_drake.robodyn.kinematics.monitor import TrajectoryMonitorParams
from r2_drake.station.config import StationConfig, load_station_config

# (YAML document, what the error must say)
BAD = (
    ("trajectory_monitor:\n  release_ratio: 2.0\n",
     "trajectory_monitor.release_ratio = 2.0; allowed range [0.0, 1.0]"),
    ("world:\n  handrails: [[0, 0, 0, 0], [0.6, 0, 0, 0], [1.2, 0, 0]]\n",
     "world.handrails[2] = [1.2, 0.0, 0.0]; expected [x, y, z, yaw]"),
    ("plant:\n  sensors:\n    seed: -1\n", "plant.sensors.seed = -1; must be >= 0"),
    ("plant:\n  electrics:\n    coulomb_velocity_scale: 0.0\n",
     "plant.electrics.coulomb_velocity_scale = 0.0; must be finite and > 0"),
    ("inverse_dynamics:\n  gravity_root: r2/head\n", "inverse_dynamics.gravity_root = 'r2/head'"),
    ("robot:\n  initial_grasp: handrail_7\n", "robot.initial_grasp = 'handrail_7'"),
    ("trajectory_manager:\n  ik:\n    max_step: 0.0\n",
     "trajectory_manager.ik.max_step = 0.0; must be > 0"),
    ("trajectory_manager:\n  generator: bang\n", "trajectory_manager.generator = 'bang'"),
    ("desired_dynamics:\n  min_damping: [5.0]\n  max_damping: [1.0]\n",
     "desired_dynamics.min_damping = [5.0] exceeds max_damping = [1.0]"),
    ("torque_limits:\n  rate: 0.0\n", "torque_limits.rate = 0.0; must be > 0"),
    ("gravity_scale:\n  rate: -1.0\n", "gravity_scale.rate = -1.0; must be > 0"),
    ("dynamics_targets:\n  gravity_scale: 1.5\n", "dynamics_targets.gravity_scale = 1.5"),
)


class LoadChecksTest(unittest.TestCase):
    def setUp(self):
        self.dir = Path(self.enterContext(tempfile.TemporaryDirectory()))
        self.path = self.dir / "station.yaml"

    def test_a_bad_value_names_the_file_and_the_field(self):
        for text, expected in BAD:
            with self.subTest(expected):
                self.path.write_text(text)
                with self.assertRaises(ConfigError) as caught:
                    load_station_config(self.path)
                message = str(caught.exception)
                self.assertTrue(message.startswith(f"{self.path}: "), message)
                self.assertIn(expected, message)

    def test_an_override_names_the_file_the_set_and_the_field(self):
        self.path.write_text("name: s\n")
        with self.assertRaises(ConfigError) as caught:
            load_station_config(self.path, ["trajectory_monitor.release_ratio=2"])
        self.assertRegex(str(caught.exception),
                         rf"^{self.path} with --set trajectory_monitor.release_ratio=2: "
                         r"trajectory_monitor.release_ratio = 2.0")

    def test_the_defaults_and_the_shipped_configs_pass(self):
        StationConfig().check()
        for name in ("climb.yaml", "climb_legs.yaml", "draw.yaml", "interact.yaml",
                     "bench.yaml"):
            with self.subTest(name):
                load_station_config(name)

    def test_a_system_built_in_code_refuses_too(self):
        with self.assertRaisesRegex(ConfigError, r"^release_ratio = 0.0; must be > 0"):
            TrajectoryMonitorParams(release_ratio=0.0).check()
        with self.assertRaisesRegex(ConfigError, r"^panel_size = \[3.0\]"):
            WorldConfig(panel_size=[3.0]).check()


class CommandLineRefusalTest(unittest.TestCase):
    def run_cli(self, argv):
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr):
            status = cli.main(argv)
        return status, stderr.getvalue()

    def test_an_unwritable_out_folder_exits_2_with_the_path_and_the_reason(self):
        with tempfile.TemporaryDirectory() as folder:
            blocker = Path(folder) / "a_file"
            blocker.write_text("")
            out = blocker / "out"
            with mock.patch("r2_drake.commands.render.run") as run:
                status, stderr = self.run_cli(["render", "--variant", "legs", "--out", str(out)])
            run.assert_not_called()
        self.assertEqual(status, 2)
        self.assertIn(f"--out {str(out)!r} is not a writable folder: Not a directory", stderr)
        if Path("/proc").is_dir():
            status, stderr = self.run_cli(["render", "--variant", "legs", "--out",
                                           "/proc/forbidden"])
            self.assertEqual(status, 2)
            self.assertIn("'/proc/forbidden' is not a writable folder", stderr)

    def test_a_bad_config_exits_2_naming_the_file_and_the_field(self):
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "bad.yaml"
            path.write_text("trajectory_monitor:\n  release_ratio: 2.0\n")
            status, stderr = self.run_cli(["climb", "--config", str(path), "--out",
                                           str(Path(folder) / "out"), "--no-html"])
        self.assertEqual(status, 2)
        self.assertIn(f"{path}: trajectory_monitor.release_ratio = 2.0", stderr)
        self.assertNotIn("Traceback", stderr)

    def test_only_refusals_exit_2_a_bug_keeps_its_traceback(self):
        with tempfile.TemporaryDirectory() as folder:
            argv = ["render", "--variant", "legs", "--out", folder]
            with mock.patch("r2_drake.commands.render.run",
                            side_effect=ConfigError("refused")):
                self.assertEqual(self.run_cli(argv)[0], 2)
            with mock.patch("r2_drake.commands.render.run",
                            side_effect=ValueError("a bug")), \
                    self.assertRaisesRegex(ValueError, "a bug"):
                self.run_cli(argv)


if __name__ == "__main__":
    unittest.main()
