"""What the run's recorders cost: the MCAP logger and the Meshcat recording, with and without.

The climb station (`diagrams/climb.yaml`) holds its start posture on the first handrail for
`--sim-seconds` under `ExperimentHarness` in three ways: no recorders (the 50 Hz series
sinks only), MCAP log, MCAP log + Meshcat recording (written to HTML at the end, included).
Interleaved rounds, each way keeps its fastest; the overheads are ratios within one run.
Usage: python sims/bench_recording.py [--sim-seconds 2] [--rounds 3]
"""

import argparse
import tempfile
import time
from pathlib import Path

from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.station import load_station_config

WAYS = {"none": (False, False), "mcap": (True, False), "mcap+html": (True, True)}


def wall_seconds(way: str, sim_seconds: float, out: Path) -> float:
    record_mcap, record_html = WAYS[way]
    harness = ExperimentHarness(f"bench_{way.replace('+', '_')}",
                                load_station_config("climb.yaml"), out,
                                record_html=record_html, record_mcap=record_mcap)
    harness.run(0.02, lambda t: False)  # initialises; kernels loaded
    start = time.perf_counter()
    harness.run(0.02 + sim_seconds, lambda t: False)
    harness.finish()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=2.0)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    best = {}
    with tempfile.TemporaryDirectory() as out:
        for _ in range(args.rounds):
            for way in WAYS:
                wall = wall_seconds(way, args.sim_seconds, Path(out))
                best[way] = min(best.get(way, wall), wall)
    print(f"climb station holding, {args.sim_seconds} s simulated, best of {args.rounds}")
    for way, wall in best.items():
        print(f"{way:10s} {wall / args.sim_seconds:6.2f} wall s / sim s   "
              f"x{wall / best['none']:.3f} of no recorders")


if __name__ == "__main__":
    main()
