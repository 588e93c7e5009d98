"""TrajectoryMonitor: the drives' joint faults (`fault_stop`): an open bridge stops the goal
and releases that joint; the sensorless fallback is reported and drives on."""

import unittest

import numpy as np

from tests.unit.monitor_fixtures import LEG, OneTick


class TestJointFaults(OneTick):
    def test_a_drive_fault_stops_the_goal_and_releases_that_joint(self):
        """LEG[5]'s drive opened its bridge (code 4): the goal is interrupted with the fault
        named, LEG[5] released to its measured position, the others stopped (a release
        request), the monitor halted; the fault is recorded once."""
        faults = np.zeros(7)
        faults[5] = 4.0
        _, status, goal_id = self.check(0.0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.02, 0.0], faults=faults)
        self.assertEqual(status.goal(goal_id).state, "interrupted")
        self.assertIn(f"joint fault: {LEG[5]} 4 (motor speed against motor encoder)",
                      status.goal(goal_id).message)
        self.assertEqual(status.request.kind, "release")
        self.assertEqual(status.request.release_indices, (self.spec.joint_names.index(LEG[5]),))
        self.assertEqual(status.request.release_positions, (0.02,))
        self.assertTrue(status.halted)
        self.assertEqual(status.joint_faults, (LEG[5],))

    def test_a_sensorless_drive_is_reported_and_drives_on(self):
        faults = np.zeros(7)
        faults[2] = 3.0  # phase sensing lost: the drive runs sensorless, still driving
        _, status, goal_id = self.check(0.0, None, faults=faults)
        self.assertEqual(status.goal(goal_id).state, "active")
        self.assertEqual(status.joint_faults, (LEG[2],))
        self.assertTrue(any(f"joint fault: {LEG[2]} 3" in event for event in status.events))


if __name__ == "__main__":
    unittest.main()
