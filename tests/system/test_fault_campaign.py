"""`r2-sim faults --quick`: the short campaign runs end to end and writes its table."""

import json
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

FIELDS = {"signal", "kind", "joint", "detected", "detection_time_s", "max_current_over_limit",
          "time_above_bound_s", "max_torque_over_rating", "max_position_excursion_m",
          "tip_drift_m", "nan_in_plant", "crashed"}


class QuickCampaignTest(unittest.TestCase):
    def test_quick_campaign(self):
        with tempfile.TemporaryDirectory() as out:
            result = subprocess.run([sys.executable, "-m", "r2_drake", "faults", "--quick",
                                     "--out", out], capture_output=True, text=True,
                                    timeout=600)
            self.assertIn(result.returncode, (0, 1), result.stderr)  # 1: a target missed
            report = json.loads((Path(out) / "faults.json").read_text())
            self.assertGreater((Path(out) / "faults.png").stat().st_size, 1000)
        cases = {(c["signal"], c["kind"]): c for c in report["cases"]}
        self.assertEqual(len(cases), 6)
        for case in cases.values():
            self.assertEqual(set(case), FIELDS)
        totals = report["totals"]
        self.assertEqual(totals["cases"], 6)
        self.assertEqual((totals["crashes"], totals["nan_in_plant"]), (0, 0))
        self.assertEqual(report["passed"], result.returncode == 0)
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
