"""Identification's parts without a run: the excitation's multisine, the winding fit on a
winding simulated here, drive logs (MCAP and CSV alike) and the commands' refusals."""

import contextlib
import io
import tempfile
import unittest
from pathlib import Path

import numpy as np

from r2_drake import cli
from r2_drake.identification.fit import KnownFigures, fit_winding
from r2_drake.io.drive_log import COLUMNS, read_drive_log, write_drive_csv, write_drive_log
from r2_drake.joint_bench.excitation import multisine
from r2_drake.multiloop.phase_currents import phase_currents_from_q

PERIOD, JOINT = 2e-4, "r2/left_leg/joint3"
KNOWN = KnownFigures(period=PERIOD, gear_ratio=160.0, torque_constant=0.11, bus_voltage=48.0,
                     flange_inertia=1e-6, coulomb_velocity_scale=1.0, filter_cutoff=150.0,
                     filter_trim=0.05)


def winding_columns(resistance, inductance, k_e, ticks=4000, noise=0.0, seed=0):
    """Sensed columns of a winding driven by random voltages at a random speed (the exact
    discrete winding), its current seen through the two phases."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(-10.0, 10.0, ticks)
    w = 50.0 * np.sin(2.0 * np.pi * 3.0 * PERIOD * np.arange(ticks))
    a = np.exp(-resistance * PERIOD / inductance)
    i = np.zeros(ticks)
    for k in range(ticks - 1):
        i[k + 1] = a * i[k] + (1.0 - a) * (v[k] - k_e * w[k]) / resistance
    angle = 4.0 * np.cumsum(w) * PERIOD
    phase_a, phase_b = phase_currents_from_q(i, angle)
    columns = {name: np.zeros(ticks) for name in COLUMNS}
    columns.update(phase_current_a=phase_a + noise * rng.standard_normal(ticks),
                   phase_current_b=phase_b + noise * rng.standard_normal(ticks),
                   electrical_angle=angle, bridge_voltage=v, motor_velocity=w,
                   time=PERIOD * np.arange(ticks))
    return columns


def description():
    return {"joint": JOINT, "group": "leg", "period": PERIOD, "gear_ratio": 160.0,
            "torque_constant": 0.11, "pole_pairs": 4, "bus_voltage": 48.0,
            "encoder_counts_per_rev": 4096, "flange_inertia": 1e-6, "link_inertia": 4.0,
            "link_mass": 19.0, "nominal": {}, "sensors": {}, "excitation": {}}


class MultisineTest(unittest.TestCase):
    def test_peaks_at_the_peak_and_starts_at_rest(self):
        t = PERIOD * np.arange(5001)
        value, rate = multisine(t, [1.0, 3.0, 7.0], 2.5, 0.1)
        self.assertAlmostEqual(float(np.max(np.abs(value))), 2.5, places=12)
        self.assertEqual(value[0], 0.0)
        self.assertLess(abs(rate[0]), 1e-3 * np.max(np.abs(rate)))  # faded in from rest


class WindingFitTest(unittest.TestCase):
    def test_recovers_the_winding_from_noisy_phases(self):
        truth = {"resistance": 0.27, "inductance": 2.2e-4, "back_emf_constant": 0.105}
        segments = {"a": winding_columns(*truth.values(), noise=0.02)}
        nominal = {"resistance": 0.25, "inductance": 2.5e-4, "back_emf_constant": 0.11}
        fit = fit_winding(segments, KNOWN, nominal)
        for figure, value in truth.items():
            self.assertAlmostEqual(fit.estimate[figure] / value, 1.0, delta=0.005, msg=figure)
            self.assertLess(fit.standard_error[figure], 0.005 * value)
        self.assertLess(fit.residual_rms["a"], 0.05)


class DriveLogTest(unittest.TestCase):
    def setUp(self):
        self.folder = Path(tempfile.mkdtemp())
        self.segments = [("one", "current", "free", winding_columns(0.25, 2.5e-4, 0.11, 50)),
                         ("two", "velocity", "locked", winding_columns(0.25, 2.5e-4, 0.11, 30))]

    def test_mcap_and_csv_read_back_the_same(self):
        mcap = write_drive_log(self.folder / "log.mcap", description(), self.segments)
        described, segments = read_drive_log(mcap, JOINT)
        self.assertEqual([s["name"] for s in described["segments"]], ["one", "two"])
        self.assertAlmostEqual(described["segments"][1]["start"], 50 * PERIOD)
        for (name, _, _, columns) in self.segments:
            for column in COLUMNS:
                np.testing.assert_array_equal(segments[name][column], columns[column])
            np.testing.assert_allclose(segments[name]["time"], columns["time"], atol=1e-9)
        csv = write_drive_csv(self.folder / "log.csv", described, segments)
        _, again = read_drive_log(csv, JOINT)
        for name in segments:
            for column in (*COLUMNS, "time"):
                np.testing.assert_array_equal(again[name][column], segments[name][column])

    def test_bad_logs_are_refused_naming_the_file(self):
        mcap = write_drive_log(self.folder / "log.mcap", description(), self.segments)
        with self.assertRaisesRegex(ValueError, "not 'r2/left_arm/joint2'"):
            read_drive_log(mcap, "r2/left_arm/joint2")
        with self.assertRaisesRegex(ValueError, "no such file"):
            read_drive_log(self.folder / "missing.mcap", JOINT)
        (self.folder / "bare.csv").write_text("time,segment\n0,0\n")
        with self.assertRaisesRegex(ValueError, "bare.json"):
            read_drive_log(self.folder / "bare.csv", JOINT)
        (self.folder / "bare.json").write_text('{"joint": "r2/left_leg/joint3"}')
        with self.assertRaisesRegex(ValueError, "bare.csv: lacks columns"):
            read_drive_log(self.folder / "bare.csv", JOINT)


class CommandRefusalsTest(unittest.TestCase):
    def status(self, argv) -> tuple[int, str]:
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            status = cli.main(argv)
        return status, stderr.getvalue()

    def test_refusals_exit_2_with_the_reason(self):
        folder = tempfile.mkdtemp()
        cases = {
            ("identify", f"{folder}/none.mcap", "--joint", JOINT): "no such file",
            ("joint-bench", "--joint", "r2/neck/joint0", "--excite"): "no series spring",
            ("joint-bench", "--joint", JOINT, "--excite", "--tests", "current"): "--tests",
            ("joint-bench", "--joint", JOINT, "--excite", "--set",
             "excitation.free_duration=0.05"): "excitation.free_duration",
            ("joint-bench", "--joint", JOINT, "--excite", "--set",
             f"plant.actuation_overlay={folder}/none.yaml"): "plant.actuation_overlay",
        }
        for argv, reason in cases.items():
            with self.subTest(argv=argv):
                status, message = self.status([*argv[:1], *argv[1:], "--out", folder]
                                              if argv[0] == "joint-bench" else
                                              [*argv, "--out", folder])
                self.assertEqual(status, 2)
                self.assertIn(reason, message)


if __name__ == "__main__":
    unittest.main()
