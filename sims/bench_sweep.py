"""Sweep throughput with 1 and 2 LocalCluster workers (issue 12's target: 2 workers >= 1.8 x
1 worker on this 2-core machine): the same sweep of short joint-bench runs (the current-step
test, ~2 s each, mostly process start-up) run twice, runs per minute printed for each.

    .venv/bin/python sims/bench_sweep.py [--runs 8]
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
    args = parser.parse_args()
    fractions = ", ".join(f"{0.1 + 0.02 * i:.2f}" for i in range(args.runs))
    spec = ("experiment: joint-bench\nargs: {joint: r2/left_leg/joint3, tests: current}\n"
            f"grid:\n  current_step_fraction: [{fractions}]\n")
    rates = {}
    with tempfile.TemporaryDirectory(prefix="r2_bench_sweep_") as scratch:
        spec_file = Path(scratch) / "spec.yaml"
        spec_file.write_text(spec, encoding="utf-8")
        for workers in (1, 2):
            start = time.perf_counter()  # cluster start-up included, as a user sees it
            outcome = run_sweep(spec_file, Path(scratch) / f"w{workers}", workers=workers,
                                stream=io.StringIO())
            wall = time.perf_counter() - start
            if outcome.failed:
                raise SystemExit(f"{outcome.failed} runs failed with {workers} workers")
            rates[workers] = args.runs / wall * 60.0
            print(f"{workers} worker(s): {args.runs} runs in {wall:.1f} s = "
                  f"{rates[workers]:.1f} runs/min")
    ratio = rates[2] / rates[1]
    print(f"2 / 1 workers: {ratio:.2f} x (target >= 1.8: {'met' if ratio >= 1.8 else 'MISSED'})")


if __name__ == "__main__":
    main()
