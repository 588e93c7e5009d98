"""The 5 kHz hot path reproduces the golden trace (`tests/golden_trace.py`) to 1e-9 relative.

A speed change must keep every sample: the plant's state, every motor current and bridge
voltage of a moving `legs` station (0.5 s) and a moving, noisy `no_hands` one (0.2 s).
"""

import unittest

import numpy as np

from r2_drake.model.actuation import load_actuation
from tests.golden_trace import CASES, SIGNALS, run

RTOL = 1e-9


class GoldenTraceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.traces = {case.variant: run(case) for case in CASES}

    def test_no_drive_faults(self):
        """Both moves are fault-free: no drive may trip or fall back to sensorless."""
        for case in CASES:
            with self.subTest(variant=case.variant):
                np.testing.assert_array_equal(self.traces[case.variant]["joint_fault"], 0.0)

    def test_windings_within_their_current_limit(self):
        """The loop clips its command at the limit and the deadbeat winding follows within the
        tick, so no true current exceeds it (when the loops' updates saw the stepped plant,
        the legs' hard move drove 24.6 A through a 20 A leg winding)."""
        actuation = load_actuation()
        for case in CASES:
            with self.subTest(variant=case.variant):
                trace = self.traces[case.variant]
                limits = np.array([actuation.group_of(name).current_limit
                                   for name in trace["actuators"]])
                peaks = np.abs(trace["motor_current"]).max(axis=0)
                over = {name: float(peak) for name, peak, limit
                        in zip(trace["actuators"], peaks, limits, strict=True)
                        if peak > 1.001 * limit}
                self.assertEqual(over, {}, "true winding current over its limit [A]")

    def test_every_sample_matches(self):
        for case in CASES:
            with self.subTest(variant=case.variant):
                golden = np.load(case.path)
                trace = self.traces[case.variant]
                np.testing.assert_array_equal(trace["t"], golden["t"])
                for key in SIGNALS:
                    self.assertEqual(trace[key].shape, golden[key].shape, key)
                    # Relative to each channel's own scale: a channel that passes through 0
                    # (a current reversing) is held to 1e-9 of its largest magnitude.
                    scale = np.maximum(np.abs(golden[key]).max(axis=0), 1e-300)
                    error = np.abs(trace[key] - golden[key]) / scale
                    worst = np.unravel_index(np.argmax(error), error.shape)
                    self.assertLessEqual(
                        error.max(), RTOL,
                        f"{case.variant} {key}: sample {worst[0]} (t = "
                        f"{golden['t'][worst[0]]:.4f} s) channel {worst[1]} differs by "
                        f"{error.max():.3g} of the channel's scale")

    def test_robodyn_outside_an_external_station(self):
        """RoboDyn wired outside a `drive_commands: external` station (the path a user's own
        controller takes) gives the same run, sample for sample, bit for bit."""
        for case in CASES:
            with self.subTest(variant=case.variant):
                outside = run(case, robodyn_outside=True)
                inside = self.traces[case.variant]
                np.testing.assert_array_equal(outside["t"], inside["t"])
                for key in SIGNALS:
                    np.testing.assert_array_equal(outside[key], inside[key], err_msg=key)


if __name__ == "__main__":
    unittest.main()
