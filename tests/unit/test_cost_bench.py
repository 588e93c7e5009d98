"""`r2-sim bench` on a tiny run: the JSON's fields and types and the figures that do not depend
on the wall clock (never a timing value); the row and target rules on made-up timings."""

import argparse
import contextlib
import io
import json
import tempfile
import unittest
from pathlib import Path

from r2_drake.commands import cost_bench
from r2_drake.performance.station_cost import CASES, CostBenchRow, Measurement, cost_bench_row


class CostBenchCommandTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        parser = argparse.ArgumentParser()
        cost_bench.configure(parser)
        with tempfile.TemporaryDirectory() as out:
            args = parser.parse_args(["--out", out, "--sim-seconds", "0.01", "--repeats", "1",
                                      "--variants", "legs", "--profile-seconds", "0.004"])
            with contextlib.redirect_stdout(io.StringIO()):
                cls.rc = cost_bench.run(args)
            cls.result = json.loads((Path(out) / "bench.json").read_text())

    def test_rows(self):
        self.assertEqual(self.rc, 0)
        self.assertEqual(self.result["sim_seconds"], 0.01)
        (row,) = self.result["rows"]
        self.assertEqual(row["variant"], "legs")
        for field in ("plant", "plant_side", "station", "drake", "station_over_plant_side",
                      "station_over_drake", "station_over_plant"):
            self.assertIsInstance(row[field], float, field)
        self.assertEqual(row["num_actuators"], 16)  # 2 legs x (7 joints + the gripper)
        self.assertGreater(row["num_velocities"], row["num_actuators"])  # motor + spring
        self.assertEqual(list(row["us_per_tick"]), list(CASES))

    def test_targets(self):
        (target,) = self.result["targets"]
        (row,) = self.result["rows"]
        self.assertEqual((target["variant"], target["metric"], target["target"]),
                         ("legs", "station_over_plant_side", 2.0))
        self.assertEqual(target["value"], row["station_over_plant_side"])
        self.assertIsInstance(target["met"], bool)

    def test_crossings(self):
        (crossings,) = self.result["crossings"]
        self.assertEqual(crossings["variant"], "legs")
        # The elastic chain alone makes 6 output callbacks per evaluation (two a tick) and 4
        # updates: fewer would mean the count misses callbacks.
        self.assertGreaterEqual(crossings["callbacks_per_tick"], 16.0)
        self.assertGreaterEqual(crossings["evals_per_tick"], crossings["callbacks_per_tick"])

    def test_measurements(self):
        measurements = self.result["measurements"]
        self.assertEqual([m["case"] for m in measurements], list(CASES))
        by_case = {m["case"]: m for m in measurements}
        self.assertEqual(by_case["plant"]["num_python_systems"], 0)
        self.assertEqual(by_case["drake"]["num_python_systems"], 0)  # C++ only
        self.assertEqual(by_case["plant_side"]["num_python_systems"], 1)  # MotorElectrics
        self.assertGreater(by_case["station"]["num_python_systems"], 10)
        # The unactuated plant sags under gravity (about 2 mrad in these 10 ms); the station,
        # which starts with its gravity torques, holds (0.4 mrad measured).
        self.assertGreater(by_case["plant"]["max_link_drift"], 1e-3)
        self.assertLess(by_case["station"]["max_link_drift"],
                        0.5 * by_case["plant"]["max_link_drift"])

    def test_profile(self):
        profile = self.result["profile"]
        self.assertEqual(len(profile["by_file"]), 10)
        self.assertGreaterEqual(profile["total_seconds"], profile["by_file"][0]["tottime"])
        times = [e["tottime"] for e in profile["by_function"]]
        self.assertEqual(times, sorted(times, reverse=True))
        self.assertTrue(any(e["name"].startswith("r2_drake/") for e in profile["by_file"]))


class CostBenchRowTest(unittest.TestCase):
    def test_target_met_up_to_its_value(self):
        rows = [CostBenchRow(v, 34, 16, 1.0, 1.0, ratio, 1.0, ratio, 1.0, 1.0, {})
                for v, ratio in (("legs", 2.0), ("no_hands", 1.81), ("full", 2.01))]
        self.assertEqual([(t["variant"], t["value"], t["target"], t["met"])
                          for t in cost_bench.station_targets(rows)],
                         [("legs", 2.0, 2.0, True), ("no_hands", 1.81, 1.8, False),
                          ("full", 2.01, 2.0, False)])

    def test_missing_case_refused(self):
        m = Measurement("legs", "plant", 0.1, 0.2, 0.0, 2, 0, 0.0)
        with self.assertRaisesRegex(ValueError, "need"):
            cost_bench_row([m], 34, 16)

    def test_ratios(self):
        ms = [Measurement("legs", case, 0.5, wall, 0.0, 2, 0, 0.0)
              for case, wall in zip(CASES, (1.0, 2.0, 8.0, 1.0), strict=True)]
        self.assertEqual(cost_bench_row(ms, 34, 16),
                         CostBenchRow("legs", 34, 16, 2.0, 4.0, 16.0, 2.0, 4.0, 8.0, 8.0,
                                  {"plant": 400.0, "plant_side": 800.0, "station": 3200.0,
                                   "drake": 400.0}))


if __name__ == "__main__":
    unittest.main()
