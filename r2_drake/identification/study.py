"""Identification against a known truth, and what calibrating the controllers buys.

`identify_perturbed`: a drive drawn about its nominal figures (`truth.draw_truth`) is the
plant alone (plant.actuation_overlay), excited on the bench and identified from its log.
`calibration_payoff`: on that plant, the joint bench's stiffness and torque-tracking figures with
the controllers' model nominal, identified, and true (actuation_overlay, plant and
controllers, under the plant's own overlay).
"""

import dataclasses
from pathlib import Path

from r2_drake.identification.run import FIGURES, Identification, identify, write_outputs
from r2_drake.identification.truth import draw_truth, plant_figures
from r2_drake.joint_bench.config import JointBenchConfig, load_joint_bench_config
from r2_drake.joint_bench.excitation import run_excitation, write_excitation_log
from r2_drake.joint_bench.run import run_joint_bench
from r2_drake.model.actuation import load_actuation
from r2_drake.model.actuation_overlay import write_overlay

PAYOFF_TESTS = ("torque", "stiffness")
PAYOFF_METRICS = ("stiffness_measured", "stiffness_error_pct", "torque_bandwidth_hz")


@dataclasses.dataclass(frozen=True)
class PerturbedDrive:
    joint: str
    seed: int
    truth: dict  # figure -> the plant's value (friction with the joint bench's mismatch scale)
    plant_overlay: Path  # every figure of FIGURES, the plant alone
    true_overlay: Path  # the plant's figures as a controllers' model would hold them
    identification: Identification
    identified_overlay: Path


def identify_perturbed(joint: str, seed: int, out_dir, *,
                       config: JointBenchConfig | None = None) -> PerturbedDrive:
    """Draw, excite, identify; the logs and overlays under out_dir (created)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    config = config or load_joint_bench_config()
    group = load_actuation().group_of(joint)
    drawn = draw_truth(group, joint, seed)
    # every figure (damping at its nominal value), so a calibration overlaid beneath it
    # cannot change the plant
    on_plant = {**{f: getattr(group, f) for f in FIGURES}, **drawn}
    plant_overlay = write_overlay(out / "truth_plant.yaml", {joint: on_plant},
                                  header=f"drawn with seed {seed}: the plant alone")
    truth = plant_figures(on_plant, group, config.plant.electrics)
    true_overlay = write_overlay(out / "truth.yaml", {joint: truth},
                                 header="the plant's figures (friction with its mismatch)")
    excited = dataclasses.replace(config, plant=dataclasses.replace(
        config.plant, actuation_overlay=str(plant_overlay)))
    log = write_excitation_log(run_excitation(joint, config=excited), out)
    result = identify(log, joint)
    write_outputs(result, out)
    return PerturbedDrive(joint, seed, truth, plant_overlay, true_overlay, result,
                          out / "identified.yaml")


def calibration_payoff(drive: PerturbedDrive, *,
                       config: JointBenchConfig | None = None) -> dict[str, dict]:
    """{"nominal" | "identified" | "true": {metric: value}} of PAYOFF_TESTS on the plant."""
    config = config or load_joint_bench_config()
    plant = dataclasses.replace(config.plant, actuation_overlay=str(drive.plant_overlay))
    cases = {"nominal": "", "identified": str(drive.identified_overlay),
             "true": str(drive.true_overlay)}
    figures = {}
    for case, overlay in cases.items():
        run = run_joint_bench(drive.joint, tests=PAYOFF_TESTS, config=dataclasses.replace(
            config, plant=plant, actuation_overlay=overlay))
        figures[case] = {m: run.metrics[m] for m in PAYOFF_METRICS}
    return figures
