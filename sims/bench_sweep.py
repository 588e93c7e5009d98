"""Sweep throughput with 1 and 2 LocalCluster workers (target: 2 workers >= 1.8 x 1 worker
on a 2-core machine, 90 % of linear scaling): the same sweep of short joint-bench runs (the
limits test, about 8 s each, process start-up included) run twice, runs per minute printed
for each, the cluster's start-up included (as a user sees it).

    .venv/bin/python sims/bench_sweep.py [--runs 8] [--tests limits]
"""

import argparse
import io
import tempfile
import time
from pathlib import Path

from r2_drake.sweep.runner import run_sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8, help="runs in the sweep")
    parser.add_argument("--tests", default="limits", help="joint-bench tests of each run")
    parser.add_argument("--repeat", type=int, default=2, help="sweeps per worker count")
    args = parser.parse_args()
    seeds = ", ".join(str(i) for i in range(args.runs))
    spec = (f"experiment: joint-bench\nargs: {{joint: r2/left_leg/joint3, tests: '{args.tests}'}}"
            f"\ngrid:\n  plant.sensors.seed: [{seeds}]\n")
    walls = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="r2_bench_sweep_") as scratch:
        spec_file = Path(scratch) / "spec.yaml"
        spec_file.write_text(spec, encoding="utf-8")
        for attempt in range(args.repeat):
            for workers in walls:
                start = time.perf_counter()  # cluster start-up included, as a user sees it
                outcome = run_sweep(spec_file, Path(scratch) / f"w{workers}_{attempt}",
                                    workers=workers, stream=io.StringIO())
                walls[workers].append(time.perf_counter() - start)
                if outcome.failed:
                    raise SystemExit(f"{outcome.failed} runs failed with {workers} workers")
                print(f"{workers} worker(s): {args.runs} runs in {walls[workers][-1]:.1f} s")
    rates = {w: args.runs / min(times) * 60.0 for w, times in walls.items()}
    for workers, rate in rates.items():
        print(f"{workers} worker(s), best of {args.repeat}: {rate:.1f} runs/min")
    ratio = rates[2] / rates[1]
    print(f"2 / 1 workers: {ratio:.2f} x (target >= 1.8: {'met' if ratio >= 1.8 else 'MISSED'})")


if __name__ == "__main__":
    main()
