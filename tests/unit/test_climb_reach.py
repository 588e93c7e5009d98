"""The climb's reach check (`climb_start.start_posture`, `check_reachable`) on the handrail
runs of `diagrams/sweeps/handrail_runs.yaml`, the corners of the envelope the climb is built
for (turns up to 0.5 rad, 15 cm sideways, 5 cm up, 0.5-0.65 m apart): each is accepted, and
such a run stretched to 1.1-1.4 m between rails is refused before anything moves, naming the
rail. The sweep itself climbs them (its report: every target on every run)."""

import dataclasses
import tempfile
import unittest
from pathlib import Path

import numpy as np

from r2_drake.experiments.climb import ClimbScript
from r2_drake.experiments.climb_params import ClimbParams
from r2_drake.experiments.climb_start import start_posture
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.model.world import grasp_map
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.station import load_station_config
from r2_drake.sweep.spec import load_sweep_spec

RUNS = load_sweep_spec(DIAGRAMS_DIR / "sweeps" / "handrail_runs.yaml").grid["world.handrails"]


class ReachCheckTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory()
        cls.config = load_station_config("climb.yaml")
        harness = ExperimentHarness("reach", cls.config, Path(cls._tmp.name), record_html=False)
        cls.climb = ClimbScript(harness, ClimbParams(steps=3))

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def start_on(self, rails):
        """The climb's start posture on `rails` (its reach check included)."""
        world = dataclasses.replace(self.config.world, handrails=rails, seat_track=[])
        self.climb.map = grasp_map(world)
        return start_posture(self.climb, dataclasses.replace(self.config, world=world))

    def test_the_envelope_is_within_reach(self):
        self.assertEqual(len(RUNS), 6)
        for rails in RUNS:
            with self.subTest(rails=rails):
                posture = self.start_on(rails)
                self.assertTrue(all(np.isfinite(list(posture.values()))))

    def test_a_run_stretched_beyond_reach_is_refused(self):
        for rails in (RUNS[0], RUNS[4]):  # a turn; everything at once
            stretched = [[2.2 * x, 2.2 * y, z, yaw] for x, y, z, yaw in rails]
            with self.subTest(rails=rails), self.assertRaisesRegex(
                    ValueError, r"world\.handrails\[\d\] \(handrail_\d, its grasp point at .*"
                                r"cannot reach it from handrail_\d"):
                self.start_on(stretched)


if __name__ == "__main__":
    unittest.main()
