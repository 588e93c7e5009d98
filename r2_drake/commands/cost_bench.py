"""The cost bench: time the station against its plant alone and against Drake's C++ controllers.

Writes DIR/bench.json and prints wall seconds per simulated second (and us per 5 kHz tick)
for each variant: the bare plant, the plant side (plant + motor electrics at zero voltage),
the whole station, and the plant under a C++ joint PD at the Multi-Loop rates with gravity
compensation at 50 Hz; the ratios station / plant side, / drake, / plant; the Python
callbacks and Evals per tick of the station; then the cProfile of a station run by source
file (one system per file) and by function.
"""

import dataclasses
import json

from r2_drake.commands.common import add_out_argument, count, nonnegative_number, positive_number
from r2_drake.performance.station_cost import (
    COST_BENCH_VARIANTS,
    PD_BANDWIDTH,
    SETUP,
    WARMUP_STEPS,
    CostBenchRow,
    cost_bench_row,
    count_crossings,
    measure_all,
    plant_size,
    profile_station,
)

CROSSINGS_SECONDS = 0.02  # s of station run whose Python calls are counted
# Targets (a benchmark, not a timed test): the station at most this many times the plant
# with its electrics, 2.0 on every variant (the Python controllers at most double it) and
# the tighter 1.8 that no_hands has had to meet.
STATION_OVER_PLANT_SIDE_TARGETS = {"legs": 2.0, "no_hands": 1.8, "full": 2.0}


def configure(parser) -> None:
    add_out_argument(parser, "bench")
    parser.add_argument("--sim-seconds", type=positive_number, default=0.3,
                        help="simulated seconds timed per diagram (default 0.3)")
    parser.add_argument("--repeats", type=count, default=3,
                        help="rounds over all diagrams; each keeps its fastest (default 3)")
    parser.add_argument("--variants", nargs="+", default=list(COST_BENCH_VARIANTS),
                        choices=list(COST_BENCH_VARIANTS), help="R2 model variants to time")
    parser.add_argument("--profile-seconds", type=nonnegative_number, default=0.1,
                        help="simulated seconds of the profiled station run of the first "
                             "variant; 0: no profile (default 0.1)")


def run(args) -> int:
    result = cost_bench(args.variants, args.sim_seconds, args.repeats, args.profile_seconds)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "bench.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(table(result))
    print(f"wrote {path}")
    return 0


def cost_bench(variants, sim_seconds: float, repeats: int, profile_seconds: float) -> dict:
    """The cost bench as a JSON-ready dict (the schema `table` prints)."""
    measurements = measure_all(variants, sim_seconds, repeats)
    rows = [cost_bench_row([m for m in measurements if m.variant == v], *plant_size(v))
            for v in variants]
    result = {
        "setup": SETUP,
        "sim_seconds": sim_seconds,
        "repeats": repeats,
        "warmup_steps": WARMUP_STEPS,
        "cases": {
            "plant": "bare series-elastic plant (SAP, 5 kHz), zero actuation",
            "plant_side": "plant + MotorElectrics (Python), zero bridge voltage",
            "station": "plant, electrics, sensors, all Multi-Loop chains, RoboDyn, holding",
            "drake": f"plant + C++ joint PD (AffineSystem, {PD_BANDWIDTH} rad/s on the "
                     "reflected rotor) behind ZOHs at the Multi-Loop periods + C++ "
                     "InverseDynamics gravity compensation behind a 0.02 s ZOH",
        },
        "rows": [dataclasses.asdict(r) for r in rows],
        "targets": station_targets(rows),
        "crossings": [dataclasses.asdict(count_crossings(v, CROSSINGS_SECONDS))
                      for v in variants],
        "measurements": [dict(dataclasses.asdict(m), wall_per_sim_second=m.wall_per_sim_second)
                         for m in measurements],
    }
    if profile_seconds > 0:
        total, by_file, by_function = profile_station(variants[0], profile_seconds)
        result["profile"] = {
            "variant": variants[0], "sim_seconds": profile_seconds, "total_seconds": total,
            "by_file": [dataclasses.asdict(e) for e in by_file],
            "by_function": [dataclasses.asdict(e) for e in by_function],
        }
    return result


def station_targets(rows: list[CostBenchRow]) -> list[dict]:
    """Each row's station / plant side ratio against its variant's target (met up to it)."""
    return [{"variant": r.variant, "metric": "station_over_plant_side",
             "value": r.station_over_plant_side,
             "target": STATION_OVER_PLANT_SIDE_TARGETS[r.variant],
             "met": r.station_over_plant_side <= STATION_OVER_PLANT_SIDE_TARGETS[r.variant]}
            for r in rows]


def table(result: dict) -> str:
    lines = [f"setup: {result['setup']}; {result['sim_seconds']} s simulated per diagram, "
             f"best of {result['repeats']}",
             "wall s / sim s:",
             f"{'variant':9s} {'nv':>3s} {'nu':>3s} {'plant':>7s} {'+elec':>7s} "
             f"{'station':>8s} {'st/+elec':>9s} {'drake':>7s} {'st/drake':>9s}"]
    for r in result["rows"]:
        lines.append(f"{r['variant']:9s} {r['num_velocities']:3d} {r['num_actuators']:3d} "
                     f"{r['plant']:7.2f} {r['plant_side']:7.2f} {r['station']:8.2f} "
                     f"{r['station_over_plant_side']:9.2f} {r['drake']:7.2f} "
                     f"{r['station_over_drake']:9.2f}")
    lines.append("us per 5 kHz tick; station / bare plant; Python crossings per tick:")
    for r, c in zip(result["rows"], result["crossings"], strict=True):
        ticks = "  ".join(f"{case} {us:.0f}" for case, us in r["us_per_tick"].items())
        lines.append(f"{r['variant']:9s} {ticks}  st/plant {r['station_over_plant']:.2f}  "
                     f"callbacks {c['callbacks_per_tick']:.1f}  evals {c['evals_per_tick']:.1f}")
    for t in result["targets"]:
        lines.append(f"target {t['variant']} {t['metric']} {t['value']:.2f} <= {t['target']}: "
                     + ("met" if t["met"] else "MISSED"))
    lines.append(f"{'variant':9s} {'case':10s} {'systems':>7s} {'python':>6s} "
                 f"{'build s':>7s} {'drift rad':>9s}")
    for m in result["measurements"]:
        lines.append(f"{m['variant']:9s} {m['case']:10s} {m['num_systems']:7d} "
                     f"{m['num_python_systems']:6d} {m['build_seconds']:7.2f} "
                     f"{m['max_link_drift']:9.4f}")
    profile = result.get("profile")
    if profile:
        for key in ("by_file", "by_function"):
            lines.append(f"cProfile tottime, station {profile['variant']}, "
                         f"{profile['sim_seconds']} s simulated ({profile['total_seconds']:.3f} s "
                         f"profiled), {key.replace('_', ' ')}:")
            lines.extend(f"  {e['tottime']:7.3f} s {e['calls']:9d}  {e['name']}"
                         for e in profile[key])
    return "\n".join(lines)
