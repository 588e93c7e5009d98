"""Identification against drawn truths and the calibration's payoff, per seed and joint.

For each seed and joint: the drive drawn about its nominal figures is the plant alone,
excited and identified (each figure's truth, estimate, error and tolerance), then the
joint bench's stiffness and torque bandwidth with the controllers nominal, identified and
true. Prints both tables and writes OUT/study.json.

    .venv/bin/python sims/identification_study.py --out out_identify_study
"""

import argparse
import json
from pathlib import Path

from r2_drake.identification.run import FIGURES
from r2_drake.identification.study import calibration_payoff, identify_perturbed
from r2_drake.identification.truth import TOLERANCE


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/identification_study"))
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--joints", nargs="+",
                        default=["r2/left_leg/joint3", "r2/left_arm/joint2"])
    args = parser.parse_args()
    report = []
    for seed in args.seeds:
        for joint in args.joints:
            drive = identify_perturbed(joint, seed, args.out / f"seed{seed}" / joint)
            result = drive.identification
            rows = {}
            for f in FIGURES:
                estimate, truth = result.estimate[f], drive.truth[f]
                error = 100.0 * (estimate / truth - 1.0)
                tolerance = TOLERANCE.get(f)
                rows[f] = {"truth": truth, "estimate": estimate,
                           "standard_error": result.standard_error[f], "error_pct": error,
                           "tolerance_pct": None if tolerance is None else 100 * tolerance,
                           "passed": None if tolerance is None else abs(error) <= 100 * tolerance}
                print(f"seed {seed} {joint:20s} {f:18s} truth {truth:11.5g} estimate "
                      f"{estimate:11.5g} ({error:+6.2f} %, se {result.standard_error[f]:.2g})"
                      f" {'' if tolerance is None else ('pass' if rows[f]['passed'] else 'MISS')}"
                      f"{'' if tolerance is None else f' (<= {100 * tolerance:g} %)'}")
            payoff = calibration_payoff(drive)
            true = payoff["true"]
            for case, figures in payoff.items():
                print(f"seed {seed} {joint:20s} controllers {case:10s} " + ", ".join(
                    f"{m} {v:.4g} ({100 * (v / true[m] - 1):+.2f} % of true)"
                    for m, v in figures.items() if m != "stiffness_error_pct"))
            report.append({"seed": seed, "joint": joint, "figures": rows, "payoff": payoff})
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "study.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
