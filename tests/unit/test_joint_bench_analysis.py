"""The joint bench's friction figure from rms errors: the part a floor does not explain."""

import math
import unittest

from r2_drake.joint_bench import analysis


class FrictionPartTest(unittest.TestCase):
    def test_independent_errors_add_in_square(self):
        self.assertAlmostEqual(analysis.excess_rms(5.0, 3.0), 4.0, places=12)
        self.assertEqual(analysis.excess_rms(2.0, 0.0), 2.0)

    def test_at_or_below_the_floor_is_zero_not_nan(self):
        self.assertEqual(analysis.excess_rms(3.0, 3.0), 0.0)
        self.assertEqual(analysis.excess_rms(2.9, 3.0), 0.0)

    def test_ratio_of_parts(self):
        self.assertAlmostEqual(analysis.part_ratio(1.0, 4.0), 0.25, places=12)
        self.assertEqual(analysis.part_ratio(0.0, 0.0), 0.0)  # nothing to remove, none left
        self.assertEqual(analysis.part_ratio(1.0, 0.0), math.inf)  # fails any target


if __name__ == "__main__":
    unittest.main()
