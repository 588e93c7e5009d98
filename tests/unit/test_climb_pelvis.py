"""Where the climb puts the pelvis for a step (`climb_start.pelvis_target`): on a straight run
along world x exactly where it always has, on a turning run along the run, facing it."""

import types
import unittest

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from r2_drake.experiments.climb_params import ClimbParams
from r2_drake.experiments.climb_start import pelvis_target
from r2_drake.model.world import WorldConfig, grasp_map


def climb_on(handrails):
    world = WorldConfig(handrails=handrails, seat_track=[])
    return types.SimpleNamespace(params=ClimbParams(), map=grasp_map(world),
                                 start_rail="handrail_0")


class PelvisTargetTest(unittest.TestCase):
    def test_a_straight_run(self):
        climb = climb_on([[0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.0, 0.0], [1.2, 0.0, 0.0, 0.0]])
        p = climb.params
        base = RigidTransform([0.6013, -0.0004, 0.0596])  # an estimate, off by a little
        X_Wr, d = pelvis_target(climb, base, "handrail_1", "handrail_2")
        np.testing.assert_array_equal(X_Wr.translation(),
                                      [0.6013 + p.pelvis_ahead, *p.pelvis_start[1:]])
        np.testing.assert_array_equal(X_Wr.rotation().matrix(), np.eye(3))
        np.testing.assert_array_equal(d, [1.0, 0.0, 0.0])

    def test_a_turning_rising_run(self):
        climb = climb_on([[0.0, 0.0, 0.0, 0.0], [0.5, 0.1, 0.04, 0.3], [0.9, 0.4, 0.05, 0.6]])
        p = climb.params
        X_Wr, d = pelvis_target(climb, climb.map["handrail_1"], "handrail_1", "handrail_2")
        yaw = np.arctan2(0.3, 0.4)
        np.testing.assert_allclose(d, [0.8, 0.6, 0.0], atol=1e-12)
        self.assertAlmostEqual(RollPitchYaw(X_Wr.rotation()).yaw_angle(), yaw, places=12)
        np.testing.assert_allclose(X_Wr.translation(), [
            0.5 + p.pelvis_ahead * 0.8, 0.1 + p.pelvis_ahead * 0.6, p.pelvis_start[2] + 0.04],
            atol=1e-12)


if __name__ == "__main__":
    unittest.main()
