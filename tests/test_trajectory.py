"""Trajectory generation (paper III-A): trapezoid and Ruckig generators behind one
interface, and breadcrumb pass-through (Cartesian: test_trajectory_cartesian.py)."""

import math
import unittest

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from r2_drake.robodyn.trajectory import (
    GENERATORS,
    JointTrajectory,
    from_breadcrumbs,
    plan_joint_trajectory,
)

TOL = 1e-9  # limits and boundary conditions
GENERATOR_NAMES = ("trapezoid", "ruckig")


def dense(trajectory, count=800):
    """Samples at `count` times over [0, duration] plus the end points."""
    times = np.linspace(0.0, trajectory.duration, count)
    samples = [trajectory.sample(t) for t in times]
    q, v, a = (np.array(column) for column in zip(*samples, strict=True))
    return times, q, v, a


def random_problem(rng, n, *, moving=True):
    """Random limits and boundary states within them (velocities up to 0.9 v_max so the
    end ramps of the trapezoid have room)."""
    v_max = rng.uniform(0.5, 2.0, n)
    a_max = rng.uniform(0.5, 4.0, n)
    problem = dict(q0=rng.uniform(-2, 2, n), qf=rng.uniform(-2, 2, n), v_max=v_max, a_max=a_max)
    if moving:
        problem.update(
            v0=rng.uniform(-0.9, 0.9, n) * v_max,
            vf=rng.uniform(-0.9, 0.9, n) * v_max,
            a0=rng.uniform(-1, 1, n) * a_max,
            af=rng.uniform(-1, 1, n) * a_max,
        )
    return problem


class TrajectoryChecks(unittest.TestCase):
    def assert_limits(self, trajectory, v_max, a_max):
        _, q, v, a = dense(trajectory)
        self.assertTrue(np.all(np.isfinite(q)) and np.all(np.isfinite(v)))
        self.assertLessEqual(np.max(np.abs(v) - v_max), TOL)
        self.assertLessEqual(np.max(np.abs(a) - a_max), TOL)

    def assert_boundary(self, trajectory, problem, *, acceleration_continuous=False):
        n = problem["q0"].size
        zeros = np.zeros(n)
        start = [problem["q0"], problem.get("v0", zeros), problem.get("a0", zeros)]
        final = [problem["qf"], problem.get("vf", zeros), problem.get("af", zeros)]
        # Exactly at the ends, and continuous into them (q, v; a where the profile has it).
        eps = 1e-9
        checks = ((0.0, start), (trajectory.duration, final))
        for t, expected in checks:
            for got, want in zip(trajectory.sample(t), expected, strict=True):
                np.testing.assert_allclose(got, want, rtol=0, atol=TOL)
        near = (trajectory.sample(eps), trajectory.sample(trajectory.duration - eps))
        count = 3 if acceleration_continuous else 2
        for got, (_, want) in zip(near, checks, strict=True):
            for k in range(count):
                np.testing.assert_allclose(got[k], want[k], rtol=0, atol=1e-6)

    def assert_continuous(self, trajectory):
        """No jumps in q or v on a fine grid (steps bounded by the sampled rates), and q
        integrates v, v integrates a (trapezoidal rule)."""
        times, q, v, a = dense(trajectory, 4000)
        dt = times[1] - times[0]
        v_peak, a_peak = np.abs(v).max(axis=0), np.abs(a).max(axis=0)
        self.assertTrue(np.all(np.abs(np.diff(q, axis=0)) <= v_peak * dt * 1.01 + 1e-12))
        self.assertTrue(np.all(np.abs(np.diff(v, axis=0)) <= a_peak * dt * 1.01 + 1e-12))
        q_error = np.abs(np.diff(q, axis=0) - 0.5 * dt * (v[1:] + v[:-1]))
        self.assertLessEqual(q_error.max(), a_peak.max() * dt**2 + 1e-12)
        v_error = np.abs(np.diff(v, axis=0) - 0.5 * dt * (a[1:] + a[:-1]))
        self.assertLessEqual(v_error.max(), a_peak.max() * dt + 1e-12)


class TestGenerators(TrajectoryChecks):
    def test_interface(self):
        for name in GENERATOR_NAMES:
            trajectory = plan_joint_trajectory(
                [0.0, 1.0, 2.0], [1.0, 1.0, 0.0], v_max=1.0, a_max=2.0, generator=name
            )
            self.assertIsInstance(trajectory, JointTrajectory)
            self.assertEqual(trajectory.num_joints, 3)
            q, v, a = trajectory.sample(0.3)
            self.assertEqual((q.shape, v.shape, a.shape), ((3,), (3,), (3,)))
            # After the end: a hold at the goal.
            q, v, a = trajectory.sample(trajectory.duration + 1.0)
            np.testing.assert_array_equal(q, [1.0, 1.0, 0.0])
            np.testing.assert_array_equal(np.concatenate((v, a)), np.zeros(6))
        self.assertEqual(sorted(GENERATORS), sorted(GENERATOR_NAMES))

    def test_random_nonzero_boundaries(self):
        rng = np.random.default_rng(4)
        for trial in range(12):
            problem = random_problem(rng, 14)
            desired = None if trial % 2 else rng.uniform(0.5, 6.0)
            for name in GENERATOR_NAMES:
                with self.subTest(trial=trial, generator=name):
                    trajectory = plan_joint_trajectory(
                        **problem, duration=desired, generator=name
                    )
                    self.assertGreaterEqual(trajectory.duration, (desired or 0.0) - 1e-12)
                    self.assert_boundary(
                        trajectory, problem, acceleration_continuous=(name == "trapezoid")
                    )
                    self.assert_continuous(trajectory)
                    if name == "trapezoid":  # Ruckig may brake an initial a0 with excursion
                        self.assert_limits(trajectory, problem["v_max"], problem["a_max"])

    def test_ruckig_limits_from_rest_accelerations(self):
        rng = np.random.default_rng(5)
        for _ in range(5):
            problem = random_problem(rng, 14)
            problem["a0"] = problem["af"] = np.zeros(14)
            trajectory = plan_joint_trajectory(**problem, generator="ruckig")
            self.assert_limits(trajectory, problem["v_max"], problem["a_max"])

    def test_synchronised_rest_to_rest(self):
        """The common duration is the longest single-joint one, every joint moves until
        then, and a feasible requested duration is met exactly."""
        rng = np.random.default_rng(6)
        for trial in range(8):
            problem = random_problem(rng, 14, moving=False)
            for name in GENERATOR_NAMES:
                with self.subTest(trial=trial, generator=name):
                    together = plan_joint_trajectory(**problem, generator=name)
                    alone = [
                        plan_joint_trajectory(
                            problem["q0"][i : i + 1], problem["qf"][i : i + 1],
                            v_max=problem["v_max"][i], a_max=problem["a_max"][i],
                            generator=name,
                        ).duration
                        for i in range(14)
                    ]
                    self.assertAlmostEqual(together.duration, max(alone), delta=1e-6)
                    q, v, _ = together.sample(together.duration - 1e-3)
                    self.assertTrue(np.all(np.abs(q - problem["qf"]) > 0))
                    self.assertTrue(np.all(np.abs(v) > 0))
                    slower = plan_joint_trajectory(
                        **problem, duration=1.5 * together.duration, generator=name
                    )
                    self.assertAlmostEqual(slower.duration, 1.5 * together.duration, delta=1e-6)
                    self.assert_limits(slower, problem["v_max"], problem["a_max"])
                    self.assert_boundary(slower, problem)

    def test_trapezoid_minimum_duration_matches_ruckig_without_jerk_limit(self):
        rng = np.random.default_rng(7)
        for trial in range(20):
            problem = random_problem(rng, 7, moving=False)
            trapezoid = plan_joint_trajectory(**problem)
            ruckig = plan_joint_trajectory(
                **problem, generator="ruckig", j_max=1e6 * problem["a_max"]
            )
            with self.subTest(trial=trial):
                self.assertAlmostEqual(
                    trapezoid.duration / ruckig.duration, 1.0, delta=0.005
                )

    def test_interruption_is_continuous(self):
        rng = np.random.default_rng(8)
        for name in GENERATOR_NAMES:
            for trial in range(6):
                problem = random_problem(rng, 14, moving=False)
                running = plan_joint_trajectory(**problem, generator=name)
                t_mid = rng.uniform(0.2, 0.8) * running.duration
                q, v, a = running.sample(t_mid)
                goal = rng.uniform(-2, 2, 14)
                limits = dict(v_max=problem["v_max"], a_max=problem["a_max"])
                replanned = plan_joint_trajectory(
                    q, goal, v0=v, a0=a, **limits, generator=name
                )
                with self.subTest(generator=name, trial=trial):
                    before, after = running.sample(t_mid - 1e-7), replanned.sample(1e-7)
                    np.testing.assert_allclose(after[0], before[0], atol=1e-6)
                    np.testing.assert_allclose(after[1], before[1], atol=1e-5)
                    np.testing.assert_allclose(replanned.sample(replanned.duration)[0], goal)
                    self.assert_continuous(replanned)
                    if name == "trapezoid":
                        self.assert_limits(replanned, problem["v_max"], problem["a_max"])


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
        50 Hz breadcrumbs alias into torque jolts): the brief's 1e-4 / 3e-3 rad in 0.6 s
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


class TestBreadcrumbs(unittest.TestCase):
    times = np.array([0.0, 0.4, 1.0, 1.7])
    q = np.array([[0.0, 1.0], [0.3, 0.8], [0.2, 0.1], [1.0, 0.0]])
    v = np.array([[0.0, 0.0], [0.5, -1.0], [-0.2, -0.5], [0.0, 0.0]])
    a = np.array([[0.0, 0.0], [1.0, 2.0], [-3.0, 0.5], [0.0, 0.0]])

    def test_passes_through_every_breadcrumb(self):
        forms = (
            [(t, q) for t, q in zip(self.times, self.q, strict=True)],
            [(t, q, v) for t, q, v in zip(self.times, self.q, self.v, strict=True)],
            list(zip(self.times, self.q, self.v, self.a, strict=True)),
        )
        for order, crumbs in enumerate(forms):
            trajectory = from_breadcrumbs(crumbs)
            self.assertEqual(trajectory.duration, 1.7)
            for k, t in enumerate(self.times):
                with self.subTest(order=order, k=k):
                    q, v, a = trajectory.sample(t)
                    np.testing.assert_allclose(q, self.q[k], atol=1e-12)
                    if order >= 1:
                        np.testing.assert_allclose(v, self.v[k], atol=1e-12)
                    if order == 2:
                        np.testing.assert_allclose(a, self.a[k], atol=1e-12)
                        # C2 at the inner breadcrumbs: left limit == right limit.
                        if 0 < k < 3:
                            left = trajectory.sample(t - 1e-9)
                            np.testing.assert_allclose(left[2], a, atol=1e-6)

    def test_interpolation_matches_drake(self):
        times = np.linspace(0.0, 1.7, 57)
        linear = from_breadcrumbs(list(zip(self.times, self.q, strict=True)))
        cubic = from_breadcrumbs(list(zip(self.times, self.q, self.v, strict=True)))
        drake_linear = PiecewisePolynomial.FirstOrderHold(self.times, self.q.T)
        drake_cubic = PiecewisePolynomial.CubicHermite(self.times, self.q.T, self.v.T)
        for t in times[1:-1]:
            np.testing.assert_allclose(linear.sample(t)[0], drake_linear.value(t)[:, 0],
                                       atol=1e-12)
            q, v, a = cubic.sample(t)
            np.testing.assert_allclose(q, drake_cubic.value(t)[:, 0], atol=1e-12)
            np.testing.assert_allclose(v, drake_cubic.EvalDerivative(t, 1)[:, 0], atol=1e-12)
            np.testing.assert_allclose(a, drake_cubic.EvalDerivative(t, 2)[:, 0], atol=1e-9)

    def test_validation(self):
        cases = (
            ([(0.0, [0.0]), (0.0, [1.0])], r"times\[1\] = 0\.0 must be greater"),
            ([(0.0, [0.0]), (math.nan, [1.0])], r"times\[1\] = nan must be finite"),
            ([(0.1, [0.0]), (0.5, [1.0])], r"times\[0\] = 0\.1 must be 0"),
            ([(0.0, [0.0])], "at least 2"),
            ([(0.0, [0.0]), (1.0, [1.0, 2.0])], "one entry per joint"),
            ([(0.0, [0.0]), (1.0, [1.0], [0.0])], "lengths"),
            ([(0.0, [0.0], [math.inf]), (1.0, [1.0], [0.0])], r"v\[0, 0\] = inf"),
        )
        for crumbs, message in cases:
            with self.subTest(message=message):
                with self.assertRaisesRegex(ValueError, message):
                    from_breadcrumbs(crumbs)


if __name__ == "__main__":
    unittest.main()
