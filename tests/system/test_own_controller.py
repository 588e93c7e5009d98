"""`sims/own_controller.py`, shortened: a user's own 50 Hz controller on the drives of an
external-mode legs station holds the start posture without a jolt and moves its joint."""

import unittest

from tests.sim_scripts import load_sim


class OwnControllerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.offset = 0.3
        cls.outcome = load_sim("own_controller").run(None, hold=0.2, move=0.4, settle=0.3,
                                                     offset=cls.offset)

    def test_holds_the_start_posture_without_a_jolt(self):
        # The springs preloaded, the drives at their holding currents, the torque filter at
        # the packet's torques: commanding the measured posture holds it (to 0.1 mrad).
        self.assertLess(self.outcome.max_hold_drift_rad, 1e-4)

    def test_the_joint_moves(self):
        # An impedance of 800 N m/rad without a model of the leg's load: within 10 %.
        self.assertAlmostEqual(self.outcome.moved_rad, self.offset, delta=0.1 * self.offset)
        self.assertEqual(self.outcome.joint_faults, 0)


if __name__ == "__main__":
    unittest.main()
