"""IK from the rest posture on 100 random reachable poses per limb: 400 solves, most needing
restarts, about 90 s of CPU, so not among the unit tests."""

import unittest

import numpy as np

from r2_drake.model.posture import arm_joint_names, leg_joint_names
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from tests.unit.test_inverse_kinematics import (
    LEFT_TIP,
    POSITION_TOL,
    RIGHT_TIP,
    ROTATION_TOL,
    IkFixture,
    angle_between,
)


class ReachableFromRestTest(unittest.TestCase):
    """Every limb reaches 100 of 100 random reachable poses (forward kinematics of joint
    angles drawn within the limits) from the rest posture, a seed far from most of them
    (without restarts: 0 to 2 of 100 per limb)."""

    LIMBS = (("r2/left_palm", arm_joint_names("left")),
             ("r2/right_palm", arm_joint_names("right")),
             (LEFT_TIP, leg_joint_names("left")), (RIGHT_TIP, leg_joint_names("right")))

    def test_every_limb_reaches_100_random_poses(self):
        f = IkFixture("no_hands", "r2/robot_base")
        rest = np.clip(np.zeros(len(f.names)), f.lower, f.upper)
        for seed, (frame, joints) in enumerate(self.LIMBS, start=11):
            rng, idx = np.random.default_rng(seed), [f.names.index(n) for n in joints]
            failed = []
            for k in range(100):
                q = rest.copy()
                q[idx] = rng.uniform(f.lower[idx], f.upper[idx])
                node = IkNode(frame, f.ik.frame_pose(q, frame))
                result = f.ik.solve(rest, [node], joints)
                X = f.ik.frame_pose(result.q, frame)
                if not (result.converged and np.linalg.norm(
                        X.translation() - node.pose.translation()) < POSITION_TOL and
                        angle_between(X.rotation(), node.pose.rotation()) < ROTATION_TOL):
                    failed.append((k, result.position_residual, result.rotation_residual))
            self.assertEqual(failed, [], frame)


if __name__ == "__main__":
    unittest.main()
