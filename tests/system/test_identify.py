"""Identification on figures it never saw: for two seeds, a leg and an arm joint's drive drawn
about its nominal figures (`identification.truth`), written as a plant-only overlay, excited
on the bench with the config's sensor noise and quantisation, and identified from the log.

The tolerances are the acceptance figures (`truth.TOLERANCE`); spring damping, which has no
target, must lie within four of its own standard errors of the truth. And the calibration
pays off: on a perturbed leg drive, the joint bench's stiffness and torque bandwidth with the
controllers set to the identified figures are within 5 % of those with the true figures.
"""

import dataclasses
import json
import tempfile
import unittest
from pathlib import Path

from r2_drake import cli
from r2_drake.identification.run import FIGURES
from r2_drake.identification.study import PAYOFF_METRICS, calibration_payoff, identify_perturbed
from r2_drake.identification.truth import TOLERANCE, draw_truth, plant_figures
from r2_drake.joint_bench.config import load_joint_bench_config
from r2_drake.model.actuation import load_actuation
from r2_drake.model.actuation_overlay import write_overlay

JOINTS = ("r2/left_leg/joint3", "r2/left_arm/joint2")
SEEDS = (1, 2)


class IdentifyPerturbedDrivesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.TemporaryDirectory()
        actuation, electrics = load_actuation(), load_joint_bench_config().plant.electrics
        cls.results = {}
        for seed in SEEDS:
            for joint in JOINTS:
                group = actuation.group_of(joint)
                drawn = draw_truth(group, joint, seed)
                out = Path(cls.folder.name) / f"{seed}_{joint.replace('/', '_')}"
                overlay = write_overlay(out.with_suffix(".yaml"), {joint: drawn})
                status = cli.main(["joint-bench", "--joint", joint, "--excite", "--set",
                                   f"plant.actuation_overlay={overlay}", "--out", str(out)])
                status |= cli.main(["identify", str(out / "excitation.mcap"), "--joint",
                                    joint, "--out", str(out)])
                identified = json.loads((out / "identify.json").read_text())
                cls.results[seed, joint] = (status, plant_figures(drawn, group, electrics),
                                            identified["parameters"])

    @classmethod
    def tearDownClass(cls):
        cls.folder.cleanup()

    def test_figures_within_their_tolerances(self):
        for (seed, joint), (status, truth, parameters) in self.results.items():
            self.assertEqual(status, 0)
            for figure, tolerance in TOLERANCE.items():
                with self.subTest(seed=seed, joint=joint, figure=figure):
                    estimate = parameters[figure]["estimate"]
                    error = estimate / truth[figure] - 1.0
                    self.assertLessEqual(abs(error), tolerance, (
                        f"truth {truth[figure]:.6g}, estimate {estimate:.6g}, "
                        f"error {100 * error:+.2f} % (tolerance {100 * tolerance:g} %)"))

    def test_spring_damping_within_four_standard_errors(self):
        for (seed, joint), (_, truth, parameters) in self.results.items():
            with self.subTest(seed=seed, joint=joint):
                entry = parameters["spring_damping"]
                self.assertGreater(entry["standard_error"], 0.0)
                self.assertLessEqual(abs(entry["estimate"] - truth["spring_damping"]),
                                     4.0 * entry["standard_error"])

    def test_every_figure_reported_with_its_nominal(self):
        actuation = load_actuation()
        for (_, joint), (_, _, parameters) in self.results.items():
            self.assertEqual(sorted(parameters), sorted(FIGURES))
            for figure in FIGURES:
                self.assertEqual(parameters[figure]["nominal"],
                                 getattr(actuation.group_of(joint), figure))


class CalibrationPaysOffTest(unittest.TestCase):
    def test_identified_controllers_match_true_ones_within_5_pct(self):
        # The joint bench's runs shortened as in test_joint_bench (each still outlasts what it
        # measures: the torque bandwidth over 5-500 Hz, the stiffness after it settles).
        config = dataclasses.replace(load_joint_bench_config(), sweep_start=5.0,
                                     sweep_duration=0.6, stiffness_hold=1.0)
        with tempfile.TemporaryDirectory() as folder:
            drive = identify_perturbed(JOINTS[0], SEEDS[1], folder, config=config)
            figures = calibration_payoff(drive, config=config)
        for metric in ("stiffness_measured", "torque_bandwidth_hz"):
            with self.subTest(metric=metric):
                self.assertIn(metric, PAYOFF_METRICS)
                true, identified = figures["true"][metric], figures["identified"][metric]
                self.assertLessEqual(abs(identified / true - 1.0), 0.05, figures)
        # the perturbation matters: nominal controllers miss the true stiffness by > 5 %
        nominal = figures["nominal"]["stiffness_measured"]
        self.assertGreater(abs(nominal / figures["true"]["stiffness_measured"] - 1.0), 0.05)


if __name__ == "__main__":
    unittest.main()
