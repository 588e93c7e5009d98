"""`r2-sim faults --quick`: the short campaign runs end to end, meets every target (0 crashes,
0 NaN in the plant, ...) and writes its table."""

import json
import sys
import tempfile
import unittest
from pathlib import Path

from tests import processes

FIELDS = {"signal", "kind", "joint", "detected", "detection_time_s", "max_current_over_limit",
          "time_above_bound_s", "max_torque_over_rating", "max_position_excursion_m",
          "tip_drift_m", "nan_in_plant", "crashed"}
# The campaign's targets, each a count that must be 0 (`r2-sim faults --help`).
TARGETS = ("crashes", "nan_in_plant", "current_above_bound_too_long", "link_hold_too_late",
           "link_drift_too_large", "bridge_trip_too_late")


class QuickCampaignTest(unittest.TestCase):
    def test_quick_campaign(self):
        with tempfile.TemporaryDirectory() as out:
            result = processes.run([sys.executable, "-m", "r2_drake", "faults", "--quick",
                                    "--out", out], timeout=600)
            report = json.loads((Path(out) / "faults.json").read_text())
            self.assertEqual(result.returncode, 0, result.stdout[-2000:] + result.stderr)
            self.assertGreater((Path(out) / "faults.png").stat().st_size, 1000)
        cases = {(c["signal"], c["kind"]): c for c in report["cases"]}
        self.assertEqual(len(cases), 6)
        for case in cases.values():
            self.assertEqual(set(case), FIELDS)
        self.assertTrue(report["passed"])
        self.assertEqual(report["targets"], dict.fromkeys(TARGETS, 0))
        totals = report["totals"]
        self.assertEqual(totals["cases"], 6)
        self.assertEqual({k: totals[k] for k in TARGETS}, dict.fromkeys(TARGETS, 0))
        self.assertEqual(totals["undetected"], 0)  # every quick fault is one the drive sees
        nan = cases["spring_deflection", "nan"]  # the drive sees it at the fault's first tick
        self.assertTrue(nan["detected"])
        self.assertLess(nan["detection_time_s"], 0.001)
        link = cases["command_link", "dropout"]  # the watchdog holds the joint within 0.1 s
        self.assertTrue(link["detected"])
        self.assertLess(link["detection_time_s"], 0.1)
        self.assertLess(link["tip_drift_m"], 0.01)
        # A zeroed phase: the drive goes sensorless (fault 3) and, on its winding model stepped
        # over its own voltage, holds the true current at its limit (1.075 x when the update
        # timing was mixed; 2.04 x with the model a tick stale).
        phase = cases["phase_current_a", "zero"]
        self.assertTrue(phase["detected"])
        self.assertLess(phase["max_current_over_limit"], 1.01)
        cell = cases["load_cell", "nan"]  # the tap rule refuses it at its first sample
        self.assertTrue(cell["detected"])
        self.assertLess(cell["detection_time_s"], 0.02)
        self.assertEqual(cell["joint"], "r2/left_leg/ati")


if __name__ == "__main__":
    unittest.main()
