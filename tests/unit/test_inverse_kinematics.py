"""Multi-node pseudo-inverse IK on R2's rigid models: random reachable poses, ignored axes,
joint limits, base switching, unreachable goals."""

import unittest

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from r2_drake.model.posture import arm_joint_names, leg_joint_names, source_joint_names
from r2_drake.robodyn.kinematics.inverse_kinematics import (
    IkNode,
    IkParams,
    InverseKinematics,
    inverse_right_jacobian,
    rotation_vector,
)
from r2_drake.robodyn.rigid_models import build_r2_rigid_plant

POSITION_TOL = 1e-6  # m, ten times the IK's convergence (IkParams.position_tolerance)
ROTATION_TOL = 1e-5  # rad
LEFT_TIP, RIGHT_TIP = "r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip"


def angle_between(R1: RotationMatrix, R2: RotationMatrix) -> float:
    return R1.InvertAndCompose(R2).ToAngleAxis().angle()


class IkFixture:
    def __init__(self, variant, base):
        self.plant = build_r2_rigid_plant(variant, base)
        self.names = source_joint_names(self.plant)
        self.ik = InverseKinematics(self.plant, self.names)
        self.lower, self.upper = self.ik.position_limits()

    def random_pose(self, rng, joints, seed_spread=0.15):
        """Random q (middle of the limits, capped at +-2 rad) and a perturbed seed."""
        q = np.zeros(len(self.names))
        seed = q.copy()
        for name in joints:
            i = self.names.index(name)
            lo, hi = max(self.lower[i], -2.0), min(self.upper[i], 2.0)
            mid, half = (lo + hi) / 2, 0.8 * (hi - lo) / 2
            q[i] = rng.uniform(mid - half, mid + half)
            seed[i] = np.clip(q[i] + rng.uniform(-seed_spread, seed_spread), self.lower[i],
                              self.upper[i])
        return q, seed


class TestHelpers(unittest.TestCase):
    def test_rotation_vector_matches_drake_angle_axis(self):
        rng = np.random.default_rng(3)
        for angle in (1e-9, 0.3, 2.0, np.pi - 1e-6, np.pi - 1e-3):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            R = RotationMatrix(AngleAxis(angle, axis))
            np.testing.assert_allclose(rotation_vector(R.matrix()), angle * axis, atol=1e-8)

    def test_inverse_right_jacobian_against_finite_differences(self):
        e = np.array([0.4, -1.1, 0.7])

        def exp(w):
            n = np.linalg.norm(w)
            return RotationMatrix(AngleAxis(n, w / n)).matrix()

        h = 1e-6
        numeric = np.column_stack([(rotation_vector(exp(e) @ exp(h * d)) - e) / h
                                   for d in np.eye(3)])
        np.testing.assert_allclose(inverse_right_jacobian(e), numeric, atol=1e-5)


class TestLegsAtRobotBase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.f = IkFixture("legs", "r2/robot_base")

    def test_both_leg_tips_at_once(self):
        f, rng = self.f, np.random.default_rng(0)
        joints = leg_joint_names("left") + leg_joint_names("right")
        for _ in range(15):
            q, seed = f.random_pose(rng, joints)
            nodes = [IkNode(tip, f.ik.frame_pose(q, tip)) for tip in (LEFT_TIP, RIGHT_TIP)]
            result = f.ik.solve(seed, nodes, joints)
            self.assertTrue(result.converged, result)
            self.assertLess(result.iterations, 30)
            for node in nodes:
                X = f.ik.frame_pose(result.q, node.frame)
                self.assertLess(np.linalg.norm(X.translation() - node.pose.translation()),
                                POSITION_TOL)
                self.assertLess(angle_between(X.rotation(), node.pose.rotation()), ROTATION_TOL)
            others = [i for i, n in enumerate(f.names) if n not in joints]
            np.testing.assert_array_equal(result.q[others], seed[others])  # fixed joints

    def test_yaw_ignored_leaves_yaw_free_and_meets_the_rest(self):
        f, rng = self.f, np.random.default_rng(1)
        joints = leg_joint_names("left")
        for _ in range(10):
            q, seed = f.random_pose(rng, joints)
            X = f.ik.frame_pose(q, LEFT_TIP)
            # The target's yaw about the base z axis is off by 0.7 rad: ignored.
            target = RigidTransform(RotationMatrix.MakeZRotation(0.7) @ X.rotation(),
                                    X.translation())
            node = IkNode(LEFT_TIP, target, ("rx", "ry", "x", "y", "z"))
            result = f.ik.solve(seed, [node], joints)
            self.assertTrue(result.converged, result)
            X_new = f.ik.frame_pose(result.q, LEFT_TIP)
            self.assertLess(np.linalg.norm(X_new.translation() - X.translation()), POSITION_TOL)
            e = rotation_vector(target.rotation().matrix() @ X_new.rotation().matrix().T)
            self.assertLess(np.linalg.norm(e[:2]), ROTATION_TOL)  # a pure z rotation remains
            # With all six axes the same target is a different (reachable) pose; ignoring
            # yaw must not have solved it: the yaw residual stays.
            self.assertGreater(abs(e[2]), 1e-3)

    def test_position_only_node(self):
        f, rng = self.f, np.random.default_rng(2)
        q, seed = f.random_pose(rng, leg_joint_names("right"))
        target = f.ik.frame_pose(q, RIGHT_TIP)
        node = IkNode(RIGHT_TIP, RigidTransform(target.translation()), ("x", "y", "z"))
        result = f.ik.solve(seed, [node], leg_joint_names("right"))
        self.assertTrue(result.converged)
        p = f.ik.frame_pose(result.q, RIGHT_TIP).translation()
        self.assertLess(np.linalg.norm(p - target.translation()), POSITION_TOL)

    def test_unreachable_goal_reports_residual(self):
        f = self.f
        q = np.zeros(len(f.names))
        far = RigidTransform(f.ik.frame_pose(q, LEFT_TIP).translation() + [0.0, 0.0, 5.0])
        result = f.ik.solve(q, [IkNode(LEFT_TIP, far, ("x", "y", "z"))], leg_joint_names("left"))
        self.assertFalse(result.converged)
        self.assertGreater(result.position_residual, 3.0)  # m: the leg is ~1.5 m long

    def test_iterates_stay_within_limits(self):
        f = self.f
        knee = f.names.index("r2/left_leg/joint3")
        q, _ = f.random_pose(np.random.default_rng(4), leg_joint_names("left"))
        q[knee] = f.lower[knee] + 0.3
        target = f.ik.frame_pose(q, LEFT_TIP)
        seed = q.copy()
        seed[knee] = f.upper[knee]  # start on the limit: a step outward must be refused
        result = f.ik.solve(seed, [IkNode(LEFT_TIP, target)], leg_joint_names("left"))
        self.assertTrue(result.converged, result)

    def test_joint_pushed_past_its_limit_stops_on_it(self):
        f = self.f
        knee = f.names.index("r2/left_leg/joint3")
        q, _ = f.random_pose(np.random.default_rng(4), leg_joint_names("left"))
        q[knee] = f.upper[knee] + 0.2  # the pose that made the target is beyond the limit
        target = f.ik.frame_pose(q, LEFT_TIP).translation()
        seed = q.copy()
        seed[knee] = f.upper[knee] - 0.3
        # Only the knee free: the closest reachable point is the one on the limit.
        result = f.ik.solve(seed, [IkNode(LEFT_TIP, RigidTransform(target), ("x", "y", "z"))],
                            ["r2/left_leg/joint3"])
        self.assertEqual(result.q[knee], f.upper[knee])
        self.assertEqual(result.joints_at_limit, ("r2/left_leg/joint3",))
        self.assertFalse(result.converged)
        at_limit = q.copy()
        at_limit[knee] = f.upper[knee]
        reachable = f.ik.frame_pose(at_limit, LEFT_TIP).translation()
        self.assertAlmostEqual(result.position_residual, np.max(np.abs(reachable - target)),
                               places=9)

    def test_planning_limits_keep_the_plan_out_of_a_range(self):
        """A tip pose the leg reaches with its ankle pitch at 0.2 rad (the model allows it)
        is planned, from a seed at 0.6, with the pitch at its planning limit of 0.4 (the
        leg's seventh joint takes up the difference)."""
        f = self.f
        ankle = f.names.index("r2/left_leg/joint5")
        q, _ = f.random_pose(np.random.default_rng(4), leg_joint_names("left"))
        q[ankle] = 0.2
        target = f.ik.frame_pose(q, LEFT_TIP)
        seed = q.copy()
        seed[ankle] = 0.6
        limited = InverseKinematics(f.plant, f.names, IkParams(
            planning_limits={"r2/left_leg/joint5": [0.4, f.upper[ankle]]}))
        # Commands keep the model's range.
        np.testing.assert_array_equal(limited.position_limits()[0], f.lower)
        nodes = [IkNode(LEFT_TIP, target)]
        free = leg_joint_names("left")
        plain, planned = f.ik.solve(seed, nodes, free), limited.solve(seed, nodes, free)
        self.assertTrue(planned.converged, planned)
        self.assertGreaterEqual(planned.q[ankle], 0.4)
        self.assertLess(planned.q[ankle], 0.41)
        # Without them the same solve ends below 0.4: the limit made the difference.
        self.assertTrue(plain.converged)
        self.assertLess(plain.q[ankle], 0.4)

    def test_a_seed_outside_its_planning_range_does_not_jump(self):
        """A tracker starting with the ankle pitch at 0.2 (outside [0.4, ...]) keeps it there
        when the target needs no ankle motion: the planning range is widened to the seed,
        never the seed moved into it."""
        f = self.f
        ankle = f.names.index("r2/left_leg/joint5")
        q, _ = f.random_pose(np.random.default_rng(4), leg_joint_names("left"))
        q[ankle] = 0.2
        limited = InverseKinematics(f.plant, f.names, IkParams(
            planning_limits={"r2/left_leg/joint5": [0.4, f.upper[ankle]]}))
        result = limited.solve(q, [IkNode(LEFT_TIP, f.ik.frame_pose(q, LEFT_TIP))],
                               leg_joint_names("left"))
        self.assertTrue(result.converged)
        self.assertEqual(result.iterations, 0)
        self.assertEqual(result.q[ankle], 0.2)

    def test_limit_margin_keeps_every_joint_inside_its_range(self):
        """The knee pushed past its upper limit stops `limit_margin` short of it (the same
        solve without the margin stops on the limit: the test above)."""
        f = self.f
        knee = f.names.index("r2/left_leg/joint3")
        q, _ = f.random_pose(np.random.default_rng(4), leg_joint_names("left"))
        q[knee] = f.upper[knee] + 0.2
        target = RigidTransform(f.ik.frame_pose(q, LEFT_TIP).translation())
        seed = q.copy()
        seed[knee] = f.upper[knee] - 0.3
        kept = InverseKinematics(f.plant, f.names, IkParams(limit_margin=0.05))
        result = kept.solve(seed, [IkNode(LEFT_TIP, target, ("x", "y", "z"))],
                            ["r2/left_leg/joint3"])
        self.assertAlmostEqual(result.q[knee], f.upper[knee] - 0.05, places=12)
        self.assertEqual(result.joints_at_limit, ("r2/left_leg/joint3",))

    def test_bad_planning_limits_name_the_joint(self):
        f = self.f
        ankle = f.names.index("r2/left_leg/joint5")
        for limits, message in (
                ({"r2/nope": [0.0, 1.0]}, r"planning_limits\['r2/nope'\]: not a joint"),
                ({"r2/left_leg/joint5": [f.lower[ankle] - 0.1, 1.0]}, "outside the joint's range"),
                ({"r2/left_leg/joint5": [1.0, 0.5]}, "lower < upper"),
                ({"r2/left_leg/joint5": [0.5]}, r"expected \[lower, upper\]")):
            with self.subTest(limits=limits), self.assertRaisesRegex(ValueError, message):
                InverseKinematics(f.plant, f.names, IkParams(planning_limits=limits))
        with self.assertRaisesRegex(ValueError, r"limit_margin = -0\.1; allowed"):
            InverseKinematics(f.plant, f.names, IkParams(limit_margin=-0.1))
        with self.assertRaisesRegex(ValueError, r"limit_margin = 4 rad leaves r2/\S+ no range"):
            InverseKinematics(f.plant, f.names, IkParams(limit_margin=4))

    def test_bad_parameters(self):
        with self.assertRaisesRegex(ValueError, "max_iterations"):
            InverseKinematics(self.f.plant, self.f.names, IkParams(max_iterations=0))
        with self.assertRaisesRegex(ValueError, "restarts"):
            InverseKinematics(self.f.plant, self.f.names, IkParams(restarts=-1))
        with self.assertRaisesRegex(ValueError, "restart_iterations"):
            InverseKinematics(self.f.plant, self.f.names, IkParams(restart_iterations=0))
        with self.assertRaisesRegex(ValueError, "damping"):
            InverseKinematics(self.f.plant, self.f.names, IkParams(damping=-1.0))
        with self.assertRaisesRegex(ValueError, "not joints"):
            InverseKinematics(self.f.plant, ["r2/nope"])


class TestRootedAtGripper(unittest.TestCase):
    def test_other_leg_tip_from_left_gripper_base(self):
        f, rng = IkFixture("legs", LEFT_TIP), np.random.default_rng(5)
        joints = leg_joint_names("left") + leg_joint_names("right")
        for _ in range(8):
            q, seed = f.random_pose(rng, joints)
            node = IkNode(RIGHT_TIP, f.ik.frame_pose(q, RIGHT_TIP))
            result = f.ik.solve(seed, [node], joints)
            self.assertTrue(result.converged, result)
            X = f.ik.frame_pose(result.q, RIGHT_TIP)
            self.assertLess(np.linalg.norm(X.translation() - node.pose.translation()),
                            POSITION_TOL)
            self.assertLess(angle_between(X.rotation(), node.pose.rotation()), ROTATION_TOL)


class TestRestarts(unittest.TestCase):
    def test_a_restart_reaches_what_the_rest_seed_does_not(self):
        f, rng = IkFixture("no_hands", "r2/robot_base"), np.random.default_rng(11)
        joints = arm_joint_names("left")
        idx = [f.names.index(n) for n in joints]
        rest = np.clip(np.zeros(len(f.names)), f.lower, f.upper)
        q = rest.copy()
        q[idx] = rng.uniform(f.lower[idx], f.upper[idx])
        node = IkNode("r2/left_palm", f.ik.frame_pose(q, "r2/left_palm"))
        self.assertFalse(f.ik.solve(rest, [node], joints, restarts=0).converged)
        result = f.ik.solve(rest, [node], joints)
        self.assertTrue(result.converged, result)
        self.assertGreater(result.restarts, 0)
        others = [i for i in range(len(f.names)) if i not in idx]
        np.testing.assert_array_equal(result.q[others], rest[others])  # fixed joints kept

    def test_a_pose_solved_from_the_seed_needs_no_restart(self):
        f, rng = IkFixture("no_hands", "r2/robot_base"), np.random.default_rng(7)
        joints = arm_joint_names("left")
        q, seed = f.random_pose(rng, joints)
        node = IkNode("r2/left_palm", f.ik.frame_pose(q, "r2/left_palm"))
        with_restarts = f.ik.solve(seed, [node], joints)
        without = f.ik.solve(seed, [node], joints, restarts=0)
        self.assertEqual(with_restarts.restarts, 0)
        np.testing.assert_array_equal(with_restarts.q, without.q)
        self.assertEqual(with_restarts.iterations, without.iterations)


class TestArmAndLegOnNoHands(unittest.TestCase):
    def test_palm_and_leg_tip_at_once(self):
        f, rng = IkFixture("no_hands", "r2/robot_base"), np.random.default_rng(6)
        joints = arm_joint_names("left") + leg_joint_names("right")
        for _ in range(8):
            q, seed = f.random_pose(rng, joints)
            nodes = [IkNode(frame, f.ik.frame_pose(q, frame))
                     for frame in ("r2/left_palm", RIGHT_TIP)]
            result = f.ik.solve(seed, nodes, joints)
            self.assertTrue(result.converged, result)
            for node in nodes:
                X = f.ik.frame_pose(result.q, node.frame)
                self.assertLess(np.linalg.norm(X.translation() - node.pose.translation()),
                                POSITION_TOL)
                self.assertLess(angle_between(X.rotation(), node.pose.rotation()), ROTATION_TOL)


if __name__ == "__main__":
    unittest.main()
