"""What the experiment layer costs on top of its station, and where that time goes.

For each experiment, in one run of this script, each figure in wall seconds per simulated
second of the run loop (`ExperimentHarness.run`; build, analysis, plots and the HTML file's
writing are outside it):

- `station`: the experiment's station (its own config) under a plain Simulator, stepped one
  RoboDyn period at a time with the grasp latch applied between steps, as the harness does,
  holding its start posture: no script, recorder, log or Meshcat;
- `experiment`: the experiment as `r2-sim` runs it, HTML on (the README's commands);
- `no html`: the same with `--no-html` (the difference is the Meshcat recording's cost);
- the split of the difference: the `experiment` run and the station again under cProfile,
  each one's time put into the Python packages that spent it (a library function's time goes
  to the r2_drake code that called it, in proportion) and Drake's C++ (the plant's steps,
  SceneGraph, Meshcat, the loggers); each share times its unprofiled cost, experiment minus
  station, in wall s per simulated s. The profiler slows Python more than C++, so the split
  is approximate.

The figures are the fastest of `--rounds` interleaved rounds: on a shared 2-core machine one
run of the same diagram varies by up to 30 %.

Targets (each experiment alone on this machine, HTML on): experiment over station <= 1.15;
real-time factor of the legs-only climb >= 0.6, the draw >= 0.6, interact >= 0.45, the
whole-robot climb >= 0.4. The climbs run their first `--climb-seconds` of simulated time, the
draw one lap, interact whole; the station runs as many simulated seconds, holding.

    .venv/bin/python sims/bench_experiments.py [--only climb_legs draw] [--climb-seconds 8]
        [--rounds 2]
"""

import argparse
import cProfile
import json
import pstats
import tempfile
import time
from pathlib import Path
from unittest import mock

from pydrake.systems.framework import DiagramBuilder

from r2_drake.cli import main as r2_sim
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.station import add_station, load_station_config

# name: (r2-sim arguments, station config, real-time factor target)
EXPERIMENTS = {
    "climb_legs": (["climb", "--config", "climb_legs.yaml"], "climb_legs.yaml", 0.6),
    "climb": (["climb", "--config", "climb.yaml"], "climb.yaml", 0.4),
    "draw": (["draw", "--laps", "1"], "draw.yaml", 0.6),
    "interact": (["interact"], "interact.yaml", 0.45),
}
OVER_STATION_TARGET = 1.15
BUCKETS = ("multiloop", "plant", "robodyn", "station", "experiments", "io")
DRAKE = "Drake C++"
OTHER = "other Python"


def station_cost(config_name: str, sim_seconds: float, profile=None) -> float:
    """Wall s per simulated s of the bare station over `sim_seconds`; `profile`: a
    cProfile.Profile enabled while it steps."""
    config = load_station_config(config_name)
    builder = DiagramBuilder()
    station = add_station(builder, config)
    simulator = station.simulator(builder.Build())
    context, period = simulator.get_context(), config.robodyn_period
    simulator.AdvanceTo(period)  # the first tick's one-off work, untimed
    if profile is not None:
        profile.enable()
    start, t0 = time.perf_counter(), context.get_time()
    while context.get_time() < t0 + sim_seconds - 1e-9:
        simulator.AdvanceTo(context.get_time() + period)
        station.apply_grasps(context)
    wall = time.perf_counter() - start
    if profile is not None:
        profile.disable()
    return wall / (context.get_time() - t0)


def experiment_cost(argv: list[str], out: Path, profile=None) -> tuple[float, float]:
    """(wall s per simulated s of the run loop, simulated s) of `r2-sim ARGV --out OUT`;
    `profile`: a cProfile.Profile enabled inside the run loop only."""
    if profile is None:
        status = r2_sim([*argv, "--out", str(out)])
    else:
        run = ExperimentHarness.run

        def profiled(self, *args, **kwargs):
            profile.enable()
            try:
                return run(self, *args, **kwargs)
            finally:
                profile.disable()

        with mock.patch.object(ExperimentHarness, "run", profiled):
            status = r2_sim([*argv, "--out", str(out)])
    if status not in (0, 1):  # 1: ran, a target missed (a partial climb misses its steps)
        raise SystemExit(f"r2-sim {' '.join(argv)} exited {status}")
    summary = json.loads((out / "summary.json").read_text())
    sim_seconds = summary["run"]["stopped_at_s"]
    return summary["info"]["wall_time_s"] / sim_seconds, sim_seconds


def _bucket(key) -> str | None:
    """The owner of a profiled function by where it is defined; None: a library's, whose
    time goes to its callers."""
    filename, _, name = key
    if filename == "~":
        return DRAKE if "pydrake" in name else None
    parts = Path(filename).parts
    if "r2_drake" in parts and "site-packages" not in parts:
        below = parts[parts.index("r2_drake") + 1:]
        return below[0] if below and below[0] in BUCKETS else OTHER
    return None


def split(profile: cProfile.Profile) -> dict[str, float]:
    """Share of the profiled time per owner (BUCKETS, Drake C++, other Python)."""
    stats = pstats.Stats(profile).stats
    shares: dict = {}
    visiting: set = set()

    def owners(key) -> dict[str, float]:
        if key in shares:
            return shares[key]
        own = _bucket(key)
        if own is not None:
            return {own: 1.0}
        visiting.add(key)
        callers = stats[key][4] if key in stats else {}
        weights = {c: v[3] for c, v in callers.items() if c not in visiting and c in stats}
        total = sum(weights.values())
        result: dict[str, float] = {}
        for caller, weight in weights.items():
            for owner, share in owners(caller).items():
                result[owner] = result.get(owner, 0.0) + share * weight / (total or 1.0)
        visiting.discard(key)
        shares[key] = result if sum(result.values()) > 0 else {OTHER: 1.0}
        return shares[key]

    spent: dict[str, float] = {}
    for key, (_, _, own_time, _, _) in stats.items():
        for owner, share in owners(key).items():
            spent[owner] = spent.get(owner, 0.0) + own_time * share
    total = sum(spent.values())
    return {owner: spent.get(owner, 0.0) / total for owner in (*BUCKETS, OTHER, DRAKE)}


def _verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def measure(name: str, scratch: Path, climb_seconds: float, rounds: int) -> dict:
    """One experiment's figures: the fastest of `rounds` for each, then the profiled runs."""
    argv, config_name, rtf_target = EXPERIMENTS[name]
    if argv[0] == "climb":
        argv = [*argv, "--end-time", str(climb_seconds)]
    out = scratch / name
    best = {"station": float("inf"), "experiment": float("inf"), "no html": float("inf")}
    for _ in range(rounds):
        experiment, sim_seconds = experiment_cost(argv, out / "html")
        no_html, _ = experiment_cost([*argv, "--no-html"], out / "no_html")
        station = station_cost(config_name, sim_seconds)
        for key, value in (("station", station), ("experiment", experiment),
                           ("no html", no_html)):
            best[key] = min(best[key], value)
    profiles = {"experiment": cProfile.Profile(), "station": cProfile.Profile()}
    experiment_cost(argv, out / "profiled", profiles["experiment"])
    station_cost(config_name, sim_seconds, profiles["station"])
    shares = {key: split(profile) for key, profile in profiles.items()}
    difference = {owner: shares["experiment"][owner] * best["experiment"]
                  - shares["station"][owner] * best["station"]
                  for owner in (*BUCKETS, OTHER, DRAKE)}
    return dict(best, name=name, sim_seconds=sim_seconds, rtf_target=rtf_target,
                difference=difference)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=EXPERIMENTS, default=list(EXPERIMENTS))
    parser.add_argument("--climb-seconds", type=float, default=8.0,
                        help="simulated s of each climb (its calibration and first reach)")
    parser.add_argument("--rounds", type=int, default=2, help="timed runs of each figure")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="r2_bench_experiments_") as scratch:
        rows = [measure(name, Path(scratch), args.climb_seconds, args.rounds)
                for name in args.only]
    print(f"\n{'experiment':<11} {'sim s':>6} {'station':>8} {'exp.':>7} {'no html':>8} "
          f"{'exp./station':>13} {'real time':>10}   (wall s per simulated s, fastest of "
          f"{args.rounds})")
    for row in rows:
        ratio, rtf = row["experiment"] / row["station"], 1.0 / row["experiment"]
        print(f"{row['name']:<11} {row['sim_seconds']:6.1f} {row['station']:8.2f} "
              f"{row['experiment']:7.2f} {row['no html']:8.2f} {ratio:6.2f} "
              f"{_verdict(ratio <= OVER_STATION_TARGET):>6} {rtf:5.2f}x "
              f"{_verdict(rtf >= row['rtf_target'])} (target {row['rtf_target']}x)")
    print(f"targets: experiment / station <= {OVER_STATION_TARGET}; real time as listed")
    print("\nexperiment minus station, by owner (wall s per simulated s, from the profiles):")
    owners = (*BUCKETS, OTHER, DRAKE)
    print(f"{'experiment':<11} " + " ".join(f"{o:>12}" for o in owners))
    for row in rows:
        print(f"{row['name']:<11} " + " ".join(f"{row['difference'][o]:12.2f}"
                                               for o in owners))


if __name__ == "__main__":
    main()
