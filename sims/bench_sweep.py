"""Sweep throughput with 1 and 2 LocalCluster workers against the machine's own cap: the same
runs (short joint-bench runs, the limits test, about 3 s each, process start-up included) as
a sweep with 1 worker, with 2 workers, and without Dask as plain processes two at a time
(each the process a worker starts, `execute_run`). Two runs side by side are each slower than
one alone on a 2-core machine (memory bandwidth, the OS), so the cap is two plain runs, not
twice one worker. Target: 2 workers reach >= 0.95 of the plain pairs' throughput. Runs per
minute, best of the repeats, the cluster's start-up included (as a user sees it).

    .venv/bin/python sims/bench_sweep.py [--runs 8] [--tests limits]
"""

import argparse
import io
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from r2_drake.sweep.plan import plan_runs
from r2_drake.sweep.runner import run_sweep
from r2_drake.sweep.spec import load_sweep_spec
from r2_drake.sweep.worker import execute_run

TARGET = 0.95  # 2 workers' throughput over the plain pairs'


def plain_pairs(spec_file: Path) -> float:
    """Wall s of the spec's runs as plain processes, two at a time (no Dask)."""
    tasks = plan_runs(load_sweep_spec(spec_file), spec_file)
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(execute_run, tasks))
    wall = time.perf_counter() - start
    failed = sum(r.get("error") is not None for r in results)
    if failed:
        raise SystemExit(f"{failed} plain runs failed")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8, help="runs in the sweep")
    parser.add_argument("--tests", default="limits", help="joint-bench tests of each run")
    parser.add_argument("--repeat", type=int, default=2, help="sweeps per worker count")
    args = parser.parse_args()
    seeds = ", ".join(str(i) for i in range(args.runs))
    spec = (f"experiment: joint-bench\nargs: {{joint: r2/left_leg/joint3, tests: '{args.tests}'}}"
            f"\ngrid:\n  plant.sensors.seed: [{seeds}]\n")
    walls = {1: [], 2: [], "plain pairs": []}
    with tempfile.TemporaryDirectory(prefix="r2_bench_sweep_") as scratch:
        spec_file = Path(scratch) / "spec.yaml"
        spec_file.write_text(spec, encoding="utf-8")
        for attempt in range(args.repeat):
            walls["plain pairs"].append(plain_pairs(spec_file))
            print(f"plain pairs: {args.runs} runs in {walls['plain pairs'][-1]:.1f} s")
            for workers in (1, 2):
                start = time.perf_counter()  # cluster start-up included, as a user sees it
                outcome = run_sweep(spec_file, Path(scratch) / f"w{workers}_{attempt}",
                                    workers=workers, stream=io.StringIO())
                walls[workers].append(time.perf_counter() - start)
                if outcome.failed:
                    raise SystemExit(f"{outcome.failed} runs failed with {workers} workers")
                print(f"{workers} worker(s): {args.runs} runs in {walls[workers][-1]:.1f} s")
    rates = {w: args.runs / min(times) * 60.0 for w, times in walls.items()}
    for workers, rate in rates.items():
        print(f"{workers}{' worker(s)' if workers != 'plain pairs' else ''}, best of "
              f"{args.repeat}: {rate:.1f} runs/min")
    print(f"2 / 1 workers: {rates[2] / rates[1]:.2f} x")
    ratio = rates[2] / rates["plain pairs"]
    print(f"2 workers / plain pairs: {ratio:.2f} (target >= {TARGET}: "
          f"{'met' if ratio >= TARGET else 'MISSED'})")


if __name__ == "__main__":
    main()
