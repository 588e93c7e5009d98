"""TrajectoryMonitor: the torque-residual detector (contact_residual) replans at its threshold,
names itself, and stays off when disabled, unwatched or unconnected."""

import unittest

import numpy as np

from tests.unit.monitor_fixtures import LEG, TAU, OneTick


class TestTorqueResidual(OneTick):
    def test_torque_residual_replans_at_its_threshold_and_names_itself(self):
        # No position error; LEG[5]'s residual at 0.3 x TAU (+- a hair) with residual_ratio
        # 0.3. The external torque is minus the residual: the release moves out that way.
        for sign in (1.0, -1.0):
            residual = np.zeros(7)
            residual[5] = sign * 0.3 * TAU * (1 - 1e-9)
            _, status, goal_id = self.check(0.0, residual=residual, residual_ratio=0.3)
            self.assertEqual(status.goal(goal_id).state, "active")
            residual[5] = sign * 0.3 * TAU * (1 + 1e-9)
            _, status, goal_id = self.check(0.0, residual=residual, residual_ratio=0.3)
            self.assertEqual(status.goal(goal_id).state, "interrupted")
            self.assertIn(f"{LEG[5]} torque residual |r| = 3 > 3 N m",
                          status.goal(goal_id).message)
            self.assertNotIn("|e| k scale", status.goal(goal_id).message)
            self.assertEqual(status.request.release_indices,
                             (self.spec.joint_names.index(LEG[5]),))
            np.testing.assert_array_equal(status.release_direction, [-sign])

    def test_torque_residual_off_unwatched_or_unconnected_does_not_replan(self):
        residual = np.full(7, 100.0)
        for overrides in ({}, {"residual_ratio": 0.3, "residual_limbs": ["r2/right_leg"]}):
            with self.subTest(**overrides):
                _, status, goal_id = self.check(0.0, residual=residual, **overrides)
                self.assertEqual(status.goal(goal_id).state, "active")
        _, status, goal_id = self.check(0.0, residual_ratio=0.3)
        self.assertEqual(status.goal(goal_id).state, "active")


if __name__ == "__main__":
    unittest.main()
