"""Run the fault campaign: every fault kind on a moving leg and arm joint.

Writes DIR/faults.json (`cases`, one per fault, and `totals`, with the targets: 0 crashes,
0 NaN in the plant, the true current above 1.2 x its limit for at most 1 ms under a sensor
fault, a lost command link held within 0.1 s with its limb's tip drifting less than 1 cm, a
bridge fault detected within 2 ms) and DIR/faults.png,
prints the table; exit status 1 if a target was missed. `--quick`: six faults on the leg
(a NaN deflection, a stuck encoder, a lost phase, a speed spike, a lost command link, a NaN
from its load cell).
"""

import dataclasses
import json

from r2_drake.commands.common import add_out_argument
from r2_drake.experiments.fault_campaign import TRIP_BOUND_SECONDS, run_campaign
from r2_drake.io.mcap_log import jsonable
from r2_drake.io.plots import plot_fault_campaign


def configure(parser) -> None:
    add_out_argument(parser, "faults")
    parser.add_argument("--quick", action="store_true",
                        help="six faults on the leg instead of the whole campaign")


def run(args) -> int:
    def progress(r):
        print(f"{r.joint:20s} {r.signal:18s} {r.kind:8s} detected {str(r.detected):5s} "
              f"after {r.detection_time_s:7.4f} s  current {r.max_current_over_limit:5.2f} x "
              f"limit  above 1.2 x {1e3 * r.time_above_bound_s:5.1f} ms  torque "
              f"{r.max_torque_over_rating:5.2f} x rating  tip excursion "
              f"{1e3 * r.max_position_excursion_m:6.1f} mm"
              + (f"  drift when held {1e3 * r.tip_drift_m:5.1f} mm"
                 if r.signal == "command_link" else "")
              + f"  nan {r.nan_in_plant}" + (f"  CRASH {r.crashed}" if r.crashed else ""),
              flush=True)

    results, totals = run_campaign(quick=args.quick, progress=progress)
    targets = {"crashes": 0, "nan_in_plant": 0, "current_above_bound_too_long": 0,
               "link_hold_too_late": 0, "link_drift_too_large": 0, "bridge_trip_too_late": 0}
    met = all(totals[k] <= v for k, v in targets.items())
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "faults.json"
    path.write_text(json.dumps(jsonable({
        "cases": [dataclasses.asdict(r) for r in results], "totals": totals,
        "targets": targets, "current_bound_seconds": TRIP_BOUND_SECONDS, "passed": met}),
        indent=2, allow_nan=False) + "\n")
    plot_fault_campaign(args.out / "faults.png", results)
    print(f"totals {totals}; targets {targets}: " + ("met" if met else "MISSED"))
    print(f"wrote {path}, {args.out / 'faults.png'}")
    return 0 if met else 1
