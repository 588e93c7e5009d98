"""`r2-sim sweep`: the spec refused with the field named, the plan, and 2 x 2 sweeps of short
joint-bench runs (the current-step test only, ~2 s a run) end to end on a LocalCluster, with
2 workers, resumed, with a failed run, and on one worker of a `dask scheduler` + `dask
worker` started on the loopback address."""

import json
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path
from unittest import mock

import pyarrow.parquet as pq

from r2_drake.errors import ConfigError
from r2_drake.sweep import runner
from r2_drake.sweep.plan import plan_runs
from r2_drake.sweep.report import ReportFigure, figure_value
from r2_drake.sweep.runner import SweepOutcome, dask_client
from r2_drake.sweep.spec import load_sweep_spec
from tests import processes

SPEC = """experiment: joint-bench
args: {joint: r2/left_leg/joint3, tests: current}
grid:
  current_step_fraction: [0.2, 0.3]
  plant.electrics.coulomb_friction_scale: [1.0, 1.3]
"""
SWEEP_TIMEOUT = 300.0  # s of wall time for one of these sweeps (about 20 s alone)
# Wall-clock columns: the only ones that may differ between two sweeps of one spec.
TIMING = ("wall_s", "worker", "real_time_factor")


def _write(directory: Path, text: str, name: str = "spec.yaml") -> Path:
    path = directory / name
    path.write_text(text, encoding="utf-8")
    return path


def _results(table_rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in TIMING} for row in table_rows]


class SpecTest(unittest.TestCase):
    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="r2_sweep_spec_"))
        self.addCleanup(shutil.rmtree, self.dir)

    def assert_refused(self, text: str, *fragments: str):
        with self.assertRaises(ValueError) as caught:
            plan_runs(load_sweep_spec(_write(self.dir, text)), self.dir / "spec.yaml")
        for fragment in fragments:
            self.assertIn(fragment, str(caught.exception))

    def test_refusals_name_the_field(self):
        self.assert_refused("experiment: draw\ngrids: {}\n", "grids", "unknown key")
        self.assert_refused("experiment: walk\n", "experiment", "walk", "joint-bench")
        self.assert_refused("experiment: draw\ngrid: {robodyn_perod: [0.02]}\n",
                            "robodyn_perod", "StationConfig has")
        self.assert_refused("experiment: draw\ngrid: {plant.electrics.coulomb: [1.0]}\n",
                            "plant.electrics.coulomb", "ElectricsConfig has")
        self.assert_refused("experiment: draw\ngrid: {robodyn_period: [fast]}\n",
                            "robodyn_period = 'fast'", "expected float")
        self.assert_refused("experiment: draw\ngrid: {robodyn_period.x: [1.0]}\n",
                            "robodyn_period.x", "no fields")
        self.assert_refused("experiment: draw\ngrid: {robodyn_period: 0.02}\n",
                            "grid.robodyn_period", "expected list")
        self.assert_refused("experiment: draw\ngrid: {robodyn_period: []}\n",
                            "grid.robodyn_period: no values")
        self.assert_refused("experiment: draw\nargs: {lapz: 1}\n", "args", "--lapz")
        self.assert_refused("experiment: draw\nargs: {laps: many}\n", "args", "--laps")
        self.assert_refused("experiment: draw\nargs: {out: x}\n", "args.out")
        self.assert_refused("experiment: draw\nrandom: {uniform: {robodyn_period: [0.01, "
                            "0.02]}}\n", "random.samples = 0")
        self.assert_refused("experiment: draw\nrandom: {samples: 2, uniform: "
                            "{robodyn_period: [0.02, 0.01]}}\n", "random.uniform.robodyn_period")
        self.assert_refused("experiment: draw\nconfig: nowhere.yaml\n", "nowhere.yaml")
        self.assert_refused("experiment: draw\ngrid: {robodyn_period: [0.02]}\nreport: [{name: r, "
                            "metric: m, stat: median}]\n", "report[0].stat", "median")
        self.assert_refused("experiment: draw\ngrid: {robodyn_period: [0.02]}\nreport: [{name: r, "
                            "metric: m, where: {laps: 1}}]\n", "report[0].where", "laps")
        self.assert_refused("experiment: draw\nreport: [{name: r, metric: m, at_most: low}]\n",
                            "report[0].at_most = 'low'")
        # A value of the right type that the config's own check() refuses, before any run.
        self.assert_refused("experiment: draw\ngrid: {robodyn_period: [0.02, 0.0003]}\n",
                            "robodyn_period", "whole multiple")

    def test_plan_is_seeded_and_shares_samples_across_grid_points(self):
        text = ("experiment: draw\nargs: {laps: 1}\ngrid: {robodyn_period: [0.02, 0.01]}\n"
                "random: {samples: 3, seed: 7, uniform: {plant.electrics."
                "coulomb_friction_scale: [0.7, 1.3]}, integers: {plant.sensors.seed: [0, 99]}}\n")
        spec_file = _write(self.dir, text)
        first = plan_runs(load_sweep_spec(spec_file), spec_file)
        again = plan_runs(load_sweep_spec(spec_file), spec_file)
        self.assertEqual(len(first), 6)
        self.assertEqual([t.run_id for t in first], [t.run_id for t in again])
        self.assertEqual(len({t.run_id for t in first}), 6)
        by_period = [[t.values for t in first if t.values["robodyn_period"] == p]
                     for p in (0.02, 0.01)]
        strip = [[{k: v for k, v in s.items() if k != "robodyn_period"} for s in runs]
                 for runs in by_period]
        self.assertEqual(strip[0], strip[1])
        frictions = [s["plant.electrics.coulomb_friction_scale"] for s in strip[0]]
        self.assertEqual(len(set(frictions)), 3)
        self.assertTrue(all(0.7 <= f <= 1.3 for f in frictions))
        self.assertTrue(all(isinstance(s["plant.sensors.seed"], int) for s in strip[0]))
        self.assertIn("--laps 1 --no-html", " ".join(first[0].argv))
        self.assertIn("coulomb_friction_scale: " + repr(frictions[0]), first[0].config_text)


class ReportTest(unittest.TestCase):
    ROWS = [
        {"rate": 50, "e": 0.012, "g": [0.004, 0.002], "error": None},
        {"rate": 50, "e": 0.010, "g": [0.001, None], "error": None},
        {"rate": 500, "e": 0.010, "g": [], "error": None},
        {"rate": 500, "e": None, "g": None, "error": "exit status 2: boom"},
    ]

    def value(self, **fields) -> float:
        return figure_value(ReportFigure(name="f", **fields), self.ROWS)

    def test_statistics_over_the_selected_runs(self):
        self.assertAlmostEqual(self.value(metric="e", stat="mean", where={"rate": 50},
                                          divide_by={"rate": 500}), 1.1)
        self.assertEqual(self.value(metric="e", stat="max"), 0.012)
        self.assertEqual(self.value(metric="g", stat="max"), 0.004)  # every entry of a list
        self.assertAlmostEqual(self.value(metric="g", stat="mean"), 0.007 / 3)
        # Non-finite: a run with a null entry counts; an empty list (no entry) and the failed
        # run do not.
        self.assertEqual(self.value(metric="g", stat="nonfinite"), 1.0)
        self.assertEqual(self.value(metric="missing", stat="nonfinite"), 3.0)
        self.assertEqual(self.value(stat="failed"), 1.0)
        self.assertEqual(self.value(stat="failed", where={"rate": 50}), 0.0)


class SweepTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = Path(tempfile.mkdtemp(prefix="r2_sweep_"))
        cls.spec = _write(cls.dir, SPEC)
        cls.two = _run_sweep(cls.spec, cls.dir / "two", workers=2)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def test_2x2_sweep_end_to_end(self):
        out = self.dir / "two"
        self.assertEqual((self.two.ran, self.two.kept, self.two.failed), (4, 0, 0))
        rows = self.two.rows
        self.assertEqual([(r["current_step_fraction"], r["plant.electrics.coulomb_friction_scale"])
                          for r in rows], [(0.2, 1.0), (0.2, 1.3), (0.3, 1.0), (0.3, 1.3)])
        for row in rows:
            self.assertIsNone(row["error"])
            self.assertGreater(row["current_rise_time_s"], 0.0)
            self.assertTrue((out / "runs" / row["run_id"] / "summary.json").is_file())
            self.assertTrue((out / "runs" / row["run_id"] / "current.png").is_file())
        # The swept value reaches the run: the overshoot changes with the step size.
        self.assertNotEqual(rows[0]["current_overshoot_pct"], rows[2]["current_overshoot_pct"])
        self.assertEqual(pq.read_table(out / "results.parquet").to_pylist(), rows)
        csv_lines = (out / "results.csv").read_text().splitlines()
        self.assertEqual(csv_lines[0].split(",")[:3], ["run_id", "current_step_fraction",
                                                       "plant.electrics.coulomb_friction_scale"])
        self.assertEqual(len(csv_lines), 5)
        sweep = json.loads((out / "sweep.json").read_text())
        self.assertEqual(sweep["totals"]["runs"], 4)
        self.assertEqual(sweep["scheduler"], self.two.scheduler)
        self.assertIn("distributed", sweep["versions"])
        self.assertEqual(sorted(p.name for p in (out / "plots").iterdir()),
                         ["current_step_fraction.png",
                          "plant.electrics.coulomb_friction_scale.png"])

    def test_resume_keeps_completed_runs(self):
        out = self.dir / "resumed"
        shutil.copytree(self.dir / "two", out)
        dropped = self.two.rows[1]["run_id"]
        shutil.rmtree(out / "runs" / dropped)
        kept_record = (out / "runs" / self.two.rows[0]["run_id"] / "run.json").read_text()
        again = _run_sweep(self.spec, out, workers=1)
        self.assertEqual((again.ran, again.kept), (1, 3))
        self.assertEqual(again.rows[0], self.two.rows[0])  # wall time and worker kept too
        self.assertEqual(_results(again.rows), _results(self.two.rows))
        self.assertEqual((out / "runs" / self.two.rows[0]["run_id"] / "run.json").read_text(),
                         kept_record)

    def test_failed_run_is_a_row(self):
        spec = _write(self.dir, "experiment: joint-bench\nargs: {joint: r2/left_leg/joint3, "
                      "tests: current}\ngrid:\n  posture: [{}, {r2/bogus: 0.1}]\n"
                      "report: [{name: failed_runs, stat: failed, at_most: 0}]\n", "fail.yaml")
        out = self.dir / "fail"
        status = processes.run([sys.executable, "-m", "r2_drake", "sweep", str(spec), "--out",
                                str(out), "--workers", "2"], timeout=SWEEP_TIMEOUT).returncode
        self.assertEqual(status, 1)
        rows = pq.read_table(out / "results.parquet").to_pylist()
        self.assertEqual(len(rows), 2)
        self.assertIsNone(rows[0]["error"])
        self.assertGreater(rows[0]["current_rise_time_s"], 0.0)
        self.assertIn("r2/bogus", rows[1]["error"])
        self.assertIsNone(rows[1]["current_rise_time_s"])
        self.assertIn("r2/bogus", (out / "runs" / rows[1]["run_id"] / "stderr.txt").read_text())
        report = json.loads((out / "report.json").read_text())
        self.assertEqual(report["metrics"]["failed_runs"]["value"], 1.0)
        self.assertFalse(report["passed"])

    def start_scheduler(self, name: str) -> str:
        """A `dask scheduler` on the loopback address, stopped at the test's end; its
        address."""
        scheduler_file = self.dir / name
        scheduler = subprocess.Popen(
            [Path(sys.executable).parent / "dask", "scheduler", "--host", "127.0.0.1",
             "--port", "0", "--no-dashboard", "--scheduler-file", scheduler_file],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        self.addCleanup(_stop, scheduler)
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file():
            self.assertIsNone(scheduler.poll(), "`dask scheduler` ended before it wrote "
                              f"{scheduler_file}")
            self.assertLess(time.monotonic(), deadline, f"`dask scheduler` did not write "
                            f"{scheduler_file} within 60 s")
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        self.assertTrue(address.startswith("tcp://127.0.0.1:"))
        return address

    def test_a_cluster_without_workers_is_refused(self):
        """Runs submitted to it would wait forever: the sweep is refused, naming the
        scheduler, once no worker has joined within WORKER_WAIT_S."""
        address = self.start_scheduler("idle_scheduler.json")
        with mock.patch.object(runner, "WORKER_WAIT_S", 1.0), \
                self.assertRaises(ConfigError) as caught, dask_client(address, None):
            pass
        self.assertIn(f"--scheduler {address}: no worker joined within 1 s",
                      str(caught.exception))

    def test_same_table_on_one_worker_of_a_separately_started_dask_cluster(self):
        """The results depend neither on the cluster nor on its number of workers: one
        worker of a `dask scheduler` + `dask worker` gives the local two workers' table."""
        address = self.start_scheduler("scheduler.json")
        worker = subprocess.Popen(
            [Path(sys.executable).parent / "dask", "worker", address, "--nthreads", "1",
             "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        self.addCleanup(_stop, worker)
        remote = _run_sweep(self.spec, self.dir / "remote", scheduler=address)
        self.assertEqual(remote.scheduler, address)
        self.assertEqual(len({r["worker"] for r in remote.rows}), 1)
        self.assertEqual(_results(remote.rows), _results(self.two.rows))


def _run_sweep(spec: Path, out: Path, **options) -> SweepOutcome:
    """`run_sweep` in an interpreter of its own, bounded in time: its LocalCluster starts
    worker processes, which a parallel test runner's worker (a daemonic process) may not."""
    code = ("import dataclasses, io, json, sys\n"
            "from r2_drake.sweep.runner import run_sweep\n"
            "outcome = run_sweep(sys.argv[1], sys.argv[2], stream=io.StringIO(), "
            "**json.loads(sys.argv[3]))\n"
            "print(json.dumps(dataclasses.asdict(outcome)))\n")
    done = processes.run([sys.executable, "-c", code, str(spec), str(out), json.dumps(options)],
                         timeout=SWEEP_TIMEOUT)
    if done.returncode != 0:
        raise AssertionError(f"run_sweep failed:\n{done.stderr[-3000:]}")
    return SweepOutcome(**json.loads(done.stdout.splitlines()[-1]))


def _stop(process: subprocess.Popen) -> None:
    """Ends a `dask` command started as a process group of its own, and its workers."""
    process.terminate()
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    processes.kill_group(process.pid)


if __name__ == "__main__":
    unittest.main()
