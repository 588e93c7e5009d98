"""The drawing experiment on a perturbed left leg, its controllers nominal against identified.

Every left-leg joint's drive is drawn about its nominal figures (seed), excited on the bench
and identified (`identification.study.identify_perturbed`); the draw runs on a plant with
the drawn drives (the bench plant's figures, `truth.yaml` of each joint: draw.yaml's plant
has no friction mismatch of its own), with the controllers' model nominal, then identified
(robot.actuation_overlay). Prints the rms and largest path errors of each run.

    .venv/bin/python sims/draw_calibration.py --out out_draw_calibration [--laps 1]
"""

import argparse
import json
from pathlib import Path

import yaml

from r2_drake import cli
from r2_drake.identification.study import identify_perturbed
from r2_drake.model.actuation_overlay import write_overlay

LEFT_LEG = tuple(f"r2/left_leg/joint{i}" for i in range(7))


def merged(paths, out: Path) -> Path:
    """One overlay holding every joint of the overlay files `paths`."""
    joints = {}
    for path in paths:
        joints.update(yaml.safe_load(Path(path).read_text())["joints"])
    return write_overlay(out, joints)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/draw_calibration"))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--laps", type=int, default=1)
    args = parser.parse_args()
    drives = [identify_perturbed(j, args.seed, args.out / "identify" / j) for j in LEFT_LEG]
    plant = merged([d.true_overlay for d in drives], args.out / "left_leg_truth.yaml")
    identified = merged([d.identified_overlay for d in drives],
                        args.out / "left_leg_identified.yaml")
    results = {}
    for case, extra in (("nominal", []), ("identified",
                                          ["--set", f"robot.actuation_overlay={identified}"])):
        out = args.out / f"draw_{case}"
        cli.main(["draw", "--laps", str(args.laps), "--no-html", "--out", str(out),
                  "--set", f"plant.actuation_overlay={plant}", *extra])
        metrics = json.loads((out / "summary.json").read_text())["metrics"]
        results[case] = {m: metrics[m]["value"] for m in ("rms_path_error_m",
                                                          "max_path_error_m")}
    for case, figures in results.items():
        print(f"controllers {case:10s} " + ", ".join(f"{m} {1e3 * v:.4f} mm"
                                                     for m, v in figures.items()))
    (args.out / "draw_calibration.json").write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
