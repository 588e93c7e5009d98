"""The package as a user installs it: a wheel that carries its models and configs.

Builds the wheel with `pip wheel` (from a copy of the sources, so no build folder is left
in the checkout), installs it (no dependencies) into a temporary folder, and runs `r2-sim`
from that copy in another folder (PYTHONPATH puts it ahead of the
editable checkout): `model-info`, `render` and a short `climb` must find every model and
config inside the installed package. The dependencies are this environment's (a fresh
virtual environment would reinstall Drake on every test run).
"""

import json
import os
import shutil
import sys
import tempfile
import unittest
from pathlib import Path

from tests import processes

REPO = Path(__file__).resolve().parents[2]
SOURCES = ("pyproject.toml", "README.md", "r2_drake", "models", "diagrams")  # what a wheel needs


class WheelTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory()
        tmp = Path(cls._tmp.name)
        wheels, cls.site, cls.cwd = tmp / "wheels", tmp / "site", tmp / "elsewhere"
        cls.cwd.mkdir()
        source = tmp / "source"
        source.mkdir()
        for name in SOURCES:
            if (REPO / name).is_dir():
                shutil.copytree(REPO / name, source / name, symlinks=True,
                                ignore=shutil.ignore_patterns("__pycache__"))
            else:
                shutil.copy2(REPO / name, source / name)
        processes.run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "-q",
                       "-w", str(wheels)], timeout=300, check=True)
        (wheel,) = wheels.glob("r2_drake-*.whl")
        processes.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                       "--target", str(cls.site), str(wheel)], timeout=300, check=True)

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def r2_sim(self, *args):
        env = dict(os.environ, PYTHONPATH=str(self.site))
        return processes.run([sys.executable, "-m", "r2_drake", *args], cwd=self.cwd,
                             env=env, timeout=300)

    def test_the_installed_copy_runs(self):
        where = self.r2_sim("--help")
        self.assertEqual(where.returncode, 0, where.stderr)
        env = dict(os.environ, PYTHONPATH=str(self.site))
        found = processes.run(
            [sys.executable, "-c", "import r2_drake.paths as p; print(p.MODELS_DIR)"],
            cwd=self.cwd, env=env, timeout=120, check=True)
        self.assertEqual(Path(found.stdout.strip()), self.site / "r2_drake" / "models")

    def test_model_info(self):
        result = self.r2_sim("model-info", "--variant", "legs", "--json")
        self.assertEqual(result.returncode, 0, result.stderr)
        info = json.loads(result.stdout)
        self.assertEqual((info["variant"], info["num_actuators"]), ("legs", 16))

    def test_render(self):
        result = self.r2_sim("render", "--variant", "legs", "--out", "render")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertGreater((self.cwd / "render" / "r2_legs.html").stat().st_size, 10_000)

    def test_short_climb(self):
        # 0.3 s cannot complete a step: the run writes its files and exits 1 (targets missed).
        result = self.r2_sim("climb", "--out", "climb", "--end-time", "0.3", "--no-html")
        self.assertEqual(result.returncode, 1, result.stderr)
        summary = json.loads((self.cwd / "climb" / "summary.json").read_text())
        self.assertFalse(summary["passed"])
        self.assertGreater((self.cwd / "climb" / "climb.mcap").stat().st_size, 0)


if __name__ == "__main__":
    unittest.main()
