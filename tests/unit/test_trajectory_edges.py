"""Trajectory generation (paper III-A), the edges: trapezoid edge cases (degenerate,
overshooting, gapped and stretched moves) and bad inputs (ValueError naming the field); the
checks and random problems are test_trajectory.py's."""

import math
import unittest

import numpy as np

from r2_drake.robodyn.kinematics.generators import plan_joint_trajectory
from tests.unit.test_trajectory import GENERATOR_NAMES, TOL, TrajectoryChecks, dense, random_problem


class TestTrapezoidEdgeCases(TrajectoryChecks):
    def plan_and_check(self, **problem):
        duration = problem.pop("duration", None)
        problem = {key: np.asarray(value, dtype=float) for key, value in problem.items()}
        trajectory = plan_joint_trajectory(**problem, duration=duration)
        v_max = np.broadcast_to(problem["v_max"], problem["q0"].shape)
        a_max = np.broadcast_to(problem["a_max"], problem["q0"].shape)
        self.assert_boundary(trajectory, problem)
        self.assert_limits(trajectory, v_max, a_max)
        self.assert_continuous(trajectory)
        return trajectory

    def test_zero_displacement_at_rest(self):
        trajectory = self.plan_and_check(q0=[0.5], qf=[0.5], v_max=1, a_max=1)
        self.assertEqual(trajectory.duration, 0.0)
        trajectory = self.plan_and_check(q0=[0.5], qf=[0.5], v_max=1, a_max=1, duration=2.0)
        self.assertEqual(trajectory.duration, 2.0)
        _, q, _, _ = dense(trajectory)
        np.testing.assert_array_equal(q, 0.5)

    def test_coincident_start_and_goal_with_velocities(self):
        """Leave and come back (vf = 0 or -v0), or loop round in a requested time; with
        the same state at both ends the shortest trajectory is instantaneous."""
        for vf, duration in ((0.0, None), (-0.8, None), (0.8, 2.0)):
            with self.subTest(vf=vf, duration=duration):
                trajectory = self.plan_and_check(q0=[0.0], qf=[0.0], v0=[0.8], vf=[vf],
                                                 v_max=1, a_max=2, duration=duration)
                self.assertGreaterEqual(trajectory.duration, duration or 0.8 / 2.0)
        same = plan_joint_trajectory([0.0], [0.0], v0=[0.8], vf=[0.8], v_max=1, a_max=2)
        self.assertEqual(same.duration, 0.0)

    def test_degenerate_joint_in_synchronised_set(self):
        trajectory = self.plan_and_check(q0=[0.0, 1.0, -1.0], qf=[2.0, 1.0, -1.0],
                                         v_max=1, a_max=1)
        _, q, v, _ = dense(trajectory)
        np.testing.assert_array_equal(q[:, 1:], [[1.0, -1.0]] * len(q))
        np.testing.assert_array_equal(v[:, 1:], 0.0)

    def test_overshoot_required(self):
        """Arriving too fast to stop: pass the goal, turn round, come back."""
        trajectory = self.plan_and_check(q0=[0.0], qf=[0.1], v0=[1.0], v_max=1, a_max=1)
        _, q, _, _ = dense(trajectory)
        self.assertAlmostEqual(q.max(), 0.5, delta=1e-4)  # stopping distance v^2 / (2a)
        self.assertAlmostEqual(trajectory.duration, 1.0 + 2.0 * math.sqrt(0.4), delta=1e-9)

    def test_gap_in_feasible_durations(self):
        """Both boundary velocities point away from the goal at -1 (V = A = 1, D = -0.5):
        durations in (2 - sqrt(2), 2 + sqrt(2)) are infeasible, so a synchronised joint that
        needs 1 s pushes the common duration to 2 + sqrt(2)."""
        trajectory = self.plan_and_check(
            q0=[0.0, 0.0], qf=[-0.5, 0.25], v0=[-1.0, 0.0], vf=[-1.0, 0.0], v_max=1, a_max=1
        )
        self.assertAlmostEqual(trajectory.duration, 2.0 + math.sqrt(2.0), delta=1e-9)
        alone = self.plan_and_check(q0=[0.0], qf=[-0.5], v0=[-1.0], vf=[-1.0], v_max=1,
                                    a_max=1)
        self.assertAlmostEqual(alone.duration, 0.5, delta=1e-9)

    def test_boundary_accelerations_at_the_limits(self):
        """a0 pushing past v_max is stepped away, not ramped (the ramp would overspeed)."""
        self.plan_and_check(q0=[0.0, 0.0], qf=[1.0, -1.0], v0=[1.0, -0.5], a0=[2.0, -2.0],
                            vf=[-1.0, 0.3], af=[-2.0, 2.0], v_max=1, a_max=2)

    def assert_spread(self, trajectory, displacement, v_max, a_max, stretched):
        """Rest to rest over a duration T: each joint's peak |a| is the rule's value
        (thirds, 4.5 |d|/T^2, within the limits; else the least acceleration that meets T:
        4 |d|/T^2, or V^2/(V T - |d|) when cruising at V), and where T is at least 1.2 x
        the joint's own shortest duration no constant-acceleration phase is under T/10."""
        T = trajectory.duration
        times, _, v, a = dense(trajectory, 3000)
        d = np.abs(displacement)
        thirds = 4.5 * d / T**2
        least = np.where(2 * d / T <= v_max, 4 * d / T**2, v_max**2 / (v_max * T - d))
        within = (thirds <= a_max) & (1.5 * d / T <= v_max)
        rule = np.where(within, thirds, np.minimum(least, a_max))
        np.testing.assert_allclose(np.abs(a).max(axis=0), rule, rtol=1e-9, atol=1e-12)
        self.assertLessEqual(np.max(np.abs(v).max(axis=0) - v_max), TOL)
        dt = times[1] - times[0]
        for joint in np.flatnonzero(stretched & (d > 0)):
            sign = np.sign(np.where(np.abs(a[:, joint]) > 1e-9 * rule[joint], a[:, joint], 0))
            edges = np.flatnonzero(np.diff(sign)) + 1
            for run in np.split(sign, edges):
                if run[0] != 0:
                    with self.subTest(joint=joint):
                        self.assertGreaterEqual(run.size * dt, T / 10 - 2 * dt)

    def test_stretched_move_spreads_its_acceleration(self):
        """A small move given a long duration is not a pair of ms pulses at a_max (which
        50 Hz breadcrumbs alias into torque jolts): a 1e-4 / 3e-3 rad move in 0.6 s
        accelerates for 0.2 s at 4.5 d/T^2 (<= 0.04 rad/s^2, a_max = 2), then random
        sets synchronised to a slow joint or to a requested duration."""
        q0, step = np.array([0.1, 0.2]), np.array([1e-4, -3e-3])
        trajectory = plan_joint_trajectory(q0, q0 + step, v_max=1.0, a_max=2.0, duration=0.6)
        self.assertEqual(trajectory.duration, 0.6)
        self.assert_spread(trajectory, step, 1.0, 2.0, np.array([True, True]))
        _, _, _, a = dense(trajectory)
        self.assertLess(np.abs(a).max(), 0.02 * 2.0)
        rng = np.random.default_rng(11)
        for trial in range(6):
            problem = random_problem(rng, 14, moving=False)
            scale = rng.choice([1e-4, 1e-2, 1.0], 14)
            problem["qf"] = problem["q0"] + scale * rng.uniform(-1, 1, 14)
            problem["qf"][0] = problem["q0"][0] + 3.0  # the slow joint
            desired = None if trial % 2 else rng.uniform(1.0, 8.0)
            trajectory = plan_joint_trajectory(**problem, duration=desired)
            alone = np.array([
                plan_joint_trajectory(problem["q0"][i : i + 1], problem["qf"][i : i + 1],
                                      v_max=problem["v_max"][i], a_max=problem["a_max"][i]
                                      ).duration
                for i in range(14)
            ])
            with self.subTest(trial=trial):
                self.assert_boundary(trajectory, problem)
                self.assert_continuous(trajectory)
                self.assert_spread(trajectory, problem["qf"] - problem["q0"],
                                   problem["v_max"], problem["a_max"],
                                   trajectory.duration >= 1.2 * alone)


class TestBadInputs(unittest.TestCase):
    def assert_names(self, field, allowed, **changes):
        problem = dict(q0=[0.0, 0.0], qf=[1.0, 1.0], v_max=1.0, a_max=1.0)
        problem.update(changes)
        for name in GENERATOR_NAMES:
            with self.subTest(field=field, generator=name):
                with self.assertRaisesRegex(ValueError, field) as caught:
                    plan_joint_trajectory(**problem, generator=name)
                self.assertIn(allowed, str(caught.exception))

    def test_infeasible_or_malformed(self):
        self.assert_names(r"vf\[1\] = 1\.5", "[-1.0, 1.0]", vf=[0.0, 1.5])
        self.assert_names(r"v0\[0\] = -2", "[-1.0, 1.0]", v0=[-2.0, 0.0])
        self.assert_names(r"a0\[0\] = 3", "[-1.0, 1.0]", a0=[3.0, 0.0])
        self.assert_names(r"af\[1\]", "[-1.0, 1.0]", af=[0.0, -1.5])
        self.assert_names(r"v_max\[0\] = 0\.0", "(0, inf)", v_max=0.0)
        self.assert_names(r"a_max\[1\] = -1", "(0, inf)", a_max=[1.0, -1.0])
        self.assert_names(r"j_max\[0\] = 0\.0", "(0, inf)", j_max=0.0)
        self.assert_names(r"q0\[1\] = nan", "finite", q0=[0.0, math.nan])
        self.assert_names(r"qf\[0\] = inf", "finite", qf=[math.inf, 0.0])
        self.assert_names("qf has 3 entries", "expected 2", qf=[1.0, 1.0, 1.0])
        self.assert_names("v0 has 1 entries", "expected 2", v0=[0.0])
        self.assert_names("duration = -1", "[0, inf)", duration=-1.0)

    def test_ruckig_refuses_target_reachable_only_beyond_limits(self):
        """Arriving at v_max while decelerating means exceeding v_max just before: Ruckig
        refuses (ValueError naming the joint); the trapezoid steps the acceleration."""
        problem = dict(q0=[0.0], qf=[1.0], v_max=1.0, a_max=1.0, vf=[1.0], af=[-0.5])
        with self.assertRaisesRegex(ValueError, "ruckig refused.*joint 0.*velocity"):
            plan_joint_trajectory(**problem, generator="ruckig")
        trajectory = plan_joint_trajectory(**problem)
        _, _, v, _ = dense(trajectory)
        self.assertLessEqual(np.abs(v).max(), 1.0 + TOL)
        np.testing.assert_array_equal(trajectory.sample(trajectory.duration)[2], [-0.5])

    def test_unknown_generator_lists_names(self):
        with self.assertRaisesRegex(ValueError, r"generator = 'bang'.*\['ruckig', 'trapezoid'\]"):
            plan_joint_trajectory([0.0], [1.0], v_max=1, a_max=1, generator="bang")

    def test_sample_time_must_be_finite(self):
        trajectory = plan_joint_trajectory([0.0], [1.0], v_max=1, a_max=1)
        with self.assertRaisesRegex(ValueError, "t = nan"):
            trajectory.sample(math.nan)


if __name__ == "__main__":
    unittest.main()
