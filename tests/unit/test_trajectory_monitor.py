"""TrajectoryMonitor: exact deviation threshold, release and stop, plan resume, records,
refused commands, the command input port, with a TrajectoryManager on R2's legs."""

import math
import unittest

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.robodyn.kinematics.goals import (
    BreadcrumbGoal,
    CartesianGoal,
    JointGoal,
    Plan,
)
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from r2_drake.robodyn.kinematics.manager import TrajectoryManager
from r2_drake.robodyn.kinematics.monitor import TrajectoryMonitor, TrajectoryMonitorParams
from r2_drake.robodyn.kinematics.records import MonitorCommand
from r2_drake.robodyn.rigid_models import build_r2_rigid_models
from tests.unit.monitor_fixtures import DT, LEG, SCALE, TAU, THRESHOLD, K, OneTick, params


class TestThresholdAlone(OneTick):
    """The monitor alone, every input fixed: the replan fires exactly on crossing."""

    def test_ports(self):
        monitor = TrajectoryMonitor(self.spec, params())
        self.assertEqual(monitor.get_position_measured_input_port().size(), 7)
        self.assertEqual(monitor.get_stiffness_input_port().size(), 7)
        self.assertEqual(monitor.get_torque_limit_input_port().size(), 7)
        self.assertEqual(monitor.get_joint_fault_input_port().size(), 7)
        self.assertEqual(monitor.get_position_command_input_port().size(), 20)
        self.assertEqual(monitor.get_deviation_ratio_output_port().size(), 7)
        for port, name in ((monitor.get_trajectory_request_output_port(), "trajectory_request"),
                           (monitor.get_monitor_status_output_port(), "monitor_status"),
                           (monitor.get_command_input_port(), "command"),
                           (monitor.get_trajectory_progress_input_port(),
                            "trajectory_progress")):
            self.assertEqual(port.get_name(), name)
        self.assertEqual(monitor.monitored_joints(), tuple(LEG))

    def test_just_below_the_threshold_does_not_replan(self):
        _, status, goal_id = self.check(-THRESHOLD * (1 - 1e-9))
        self.assertEqual(status.goal(goal_id).state, "active")
        self.assertEqual(status.request.kind, "goal")
        self.assertAlmostEqual(status.deviation_ratio[3], 1.0, delta=1e-8)
        self.assertLess(status.deviation_ratio[3], 1.0)

    def test_just_above_the_threshold_replans_that_joint(self):
        error = -THRESHOLD * (1 + 1e-9)
        _, status, goal_id = self.check(error)
        self.assertEqual(status.goal(goal_id).state, "interrupted")
        self.assertIn(LEG[3], status.goal(goal_id).message)
        self.assertEqual(status.request.kind, "release")
        self.assertEqual(status.request.release_indices, (self.spec.joint_names.index(LEG[3]),))
        self.assertAlmostEqual(status.request.release_positions[0], 0.5 + error, delta=1e-15)
        self.assertTrue(status.halted)

    def test_joints_over_the_release_ratio_are_released_too(self):
        # LEG[3] over the threshold; LEG[1] at 0.6 of it (above release_ratio 0.5, pushing
        # on the same obstacle): released to its measured position; LEG[5] at 0.4: stopped.
        others = [0.0, 0.6 * THRESHOLD, 0.0, 0.0, 0.0, -0.4 * THRESHOLD, 0.0]
        _, status, _ = self.check(-THRESHOLD * 1.01, others)
        names = self.spec.joint_names
        self.assertEqual(status.request.release_indices,
                         (names.index(LEG[1]), names.index(LEG[3])))
        self.assertAlmostEqual(status.request.release_positions[0], 0.6 * THRESHOLD,
                               delta=1e-15)
        np.testing.assert_allclose(status.deviation_ratio[[1, 3, 5]], [0.6, 1.01, 0.4],
                                   rtol=1e-9)

    def test_bad_release_parameters_name_the_field(self):
        for field, value in (("release_ratio", 0.0), ("release_ratio", 1.5),
                             ("release_track_time", -0.1), ("release_tolerance", math.nan),
                             ("residual_ratio", -0.1)):
            with self.subTest(field=field, value=value), self.assertRaisesRegex(ValueError,
                                                                                 field):
                TrajectoryMonitor(self.spec, TrajectoryMonitorParams(**{field: value}))


class LoopFixture(unittest.TestCase):
    """Manager + monitor; the test plays the robot: measured = command, except that an
    obstacle can stop the knee (LEG[3]) at `self.knee_stop`."""

    @classmethod
    def setUpClass(cls):
        cls.models = build_r2_rigid_models("legs")

    def setUp(self):
        builder = DiagramBuilder()
        self.manager = builder.AddSystem(TrajectoryManager(self.models))
        self.monitor = builder.AddSystem(TrajectoryMonitor(self.manager.command_spec(),
                                                           self.monitor_params()))
        builder.Connect(self.monitor.get_trajectory_request_output_port(),
                        self.manager.get_trajectory_request_input_port())
        builder.Connect(self.manager.get_trajectory_progress_output_port(),
                        self.monitor.get_trajectory_progress_input_port())
        builder.Connect(self.manager.get_position_command_output_port(),
                        self.monitor.get_position_command_input_port())
        self.measured_port = builder.ExportInput(
            self.monitor.get_position_measured_input_port(), "position_measured")
        self.command_port = builder.ExportInput(self.monitor.get_command_input_port(),
                                                "command")
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.root = self.simulator.get_mutable_context()
        self.context = self.monitor.GetMyMutableContextFromRoot(self.root)
        self.names = self.manager.joint_names()
        self.index = [self.names.index(n) for n in LEG]
        self.knee_stop = math.inf
        self.knee_held = None
        self.diagram.get_input_port(self.measured_port).FixValue(self.root, np.zeros(7))

    def monitor_params(self):
        return params()

    def commands(self):
        c = self.manager.GetMyContextFromRoot(self.root)
        return (self.manager.get_position_command_output_port().Eval(c).copy(),
                self.manager.get_velocity_command_output_port().Eval(c).copy())

    def advance(self, until):
        history = []
        t = self.root.get_time()
        while t < until - 1e-9:
            t = round(t + DT, 9)
            self.simulator.AdvanceTo(t)
            q, v = self.commands()
            measured = q[self.index].copy()
            measured[3] = min(measured[3], self.knee_stop)
            if self.knee_held is not None:  # the obstacle moves the knee, whatever the command
                measured[3] = self.knee_held
            self.diagram.get_input_port(self.measured_port).FixValue(self.root, measured)
            history.append((q, v))
        return [np.array(x) for x in zip(*history, strict=True)]

    def status(self):
        return self.monitor.status(self.context)


class TestBreadcrumbsThroughTheMonitor(LoopFixture):
    def test_breadcrumb_list_passes_through(self):
        """A list of breadcrumbs given to the monitor's API reaches the commands unchanged at
        its breadcrumb times (paper III-A: it bypasses trajectory generation)."""
        times = (0.2, 0.4, 0.6)  # s after the goal starts (it starts from the commands)
        knee = [0.1, 0.25, 0.3]  # rad
        goal_id = self.monitor.submit_breadcrumbs(self.context, [LEG[3]], times,
                                                  [[q] for q in knee])
        self.assertEqual(self.status().goal(goal_id).kind, "breadcrumbs")
        q, _ = self.advance(1.0)
        knee_index = self.names.index(LEG[3])
        self.assertEqual(self.status().goal(goal_id).state, "done")
        started = self.status().goal(goal_id).started
        for t, expected in zip(times, knee, strict=True):
            tick = round((started + t) / DT)  # history[k]: the command held after tick k
            self.assertAlmostEqual(q[tick, knee_index], expected, delta=1e-9)


class TestReleaseAndResume(LoopFixture):
    def test_obstacle_release_stop_and_hold(self):
        self.knee_stop = 0.4
        goal = self.monitor.submit_joint_goal(self.context, {LEG[3]: 1.0, LEG[1]: 0.6})
        q, v = self.advance(4.0)
        status = self.status()
        self.assertEqual(status.goal(goal).state, "interrupted")
        self.assertTrue(status.halted)
        self.assertIn("release done", status.events[-1])
        knee, hip = self.index[3], self.index[1]
        # The knee's command comes back to where the obstacle holds it ...
        self.assertAlmostEqual(q[-1, knee], 0.4, delta=1e-12)
        # ... having gone past the obstacle by the threshold, plus two ticks of motion at
        # 0.5 rad/s (the monitor sees the previous tick's command; the manager acts on the
        # next tick), plus braking at the release's 8 rad/s^2 (and its 0.05 s end ramp).
        overshoot = THRESHOLD + 2 * 0.5 * DT + 0.5**2 / (2 * 8.0) + 0.5 * 0.05 / 2
        self.assertLess(np.max(q[:, knee]), 0.4 + overshoot)
        self.assertGreater(np.max(q[:, knee]), 0.4 + THRESHOLD)
        # The other joint of the trajectory stopped smoothly, short of its target, at rest.
        self.assertLess(q[-1, hip], 0.6)
        self.assertEqual(np.max(np.abs(v[-10:])), 0.0)
        self.assertLessEqual(np.max(np.abs(np.diff(v[:, hip]))), 1.0 * DT * (1 + 1e-9))
        self.assertLessEqual(np.max(np.abs(np.diff(q[:, hip]))), 0.5 * DT * (1 + 1e-9))

    def test_plan_resumes_from_the_interrupted_step(self):
        steps = [JointGoal({LEG[1]: 0.4}), JointGoal({LEG[3]: 0.8}), JointGoal({LEG[5]: 0.3})]
        plan_id = self.monitor.submit_plan(self.context, steps, name="three")
        self.knee_stop = 0.5
        self.advance(5.0)
        status = self.status()
        plan = status.plan(plan_id)
        self.assertEqual(plan.state, "interrupted")
        self.assertEqual(plan.interrupted_step, 1)
        self.assertEqual([status.goal(g).state for g in plan.goal_ids],
                         ["done", "interrupted", "pending"])
        first = status.goal(plan.goal_ids[0])
        self.assertLess(first.started, first.finished)
        self.knee_stop = math.inf
        resumed = self.monitor.resume(self.context, plan_id)
        q, _ = self.advance(10.0)
        status = self.status()
        plan = status.plan(plan_id)
        self.assertEqual(plan.state, "done")
        self.assertEqual(plan.resumed, 1)
        self.assertEqual(plan.goal_ids[1], resumed)
        self.assertEqual([status.goal(g).state for g in plan.goal_ids], ["done"] * 3)
        # Step 0 was not re-run: it has one record; the interrupted attempt stays recorded.
        self.assertEqual(len(status.goals), 4)
        self.assertEqual(status.goal(2).state, "interrupted")
        np.testing.assert_allclose(q[-1, [self.index[1], self.index[3], self.index[5]]],
                                   [0.4, 0.8, 0.3], atol=1e-12)
        with self.assertRaisesRegex(ValueError, "only an interrupted or failed"):
            self.monitor.resume(self.context, plan_id)

    def test_unreachable_cartesian_goal_fails_and_nothing_moves(self):
        far = RigidTransform([0.0, 0.0, 5.0])
        goal = self.monitor.submit_cartesian_goal(
            self.context, [("r2/left_leg/gripper/tip", far, ("x", "y", "z"))], LEG)
        q, v = self.advance(0.3)
        record = self.status().goal(goal)
        self.assertEqual(record.state, "failed")
        self.assertGreater(record.position_residual, 1.0)
        self.assertEqual(np.max(np.abs(q)), 0.0)


class TestReleaseFollowsTheMeasurement(LoopFixture):
    """The obstacle gives way as the force falls: the release follows the measured position
    out of the deviation (never back in) for release_track_time after the replan."""

    TRACK = 0.4  # s

    def monitor_params(self):
        return TrajectoryMonitorParams(scale=SCALE, monitored_joints=LEG, stiffness=[K],
                                       torque_limit=[TAU], release_track_time=self.TRACK)

    def run_release(self, gives_way_to, comes_back_to=None):
        """The knee blocked at 0.4 rad; at the replan the obstacle gives way to
        `gives_way_to`, 0.1 s later (optionally) it comes back to `comes_back_to`."""
        self.knee_stop = 0.4
        self.monitor.submit_joint_goal(self.context, {LEG[3]: 1.0})
        q, v = self.advance(0.02)
        while not self.status().halted:
            q, v = self.advance(self.root.get_time() + DT)
        t_replan = self.root.get_time()
        self.knee_stop = gives_way_to
        self.advance(t_replan + 0.1)
        if comes_back_to is not None:
            self.knee_held = comes_back_to
        q, v = self.advance(t_replan + 1.5)
        return q[:, self.index[3]], v[:, self.index[3]]

    def test_command_comes_to_rest_where_the_joint_is(self):
        q, v = self.run_release(0.37)
        self.assertAlmostEqual(q[-1], 0.37, delta=1e-12)  # not the 0.4 seen at detection
        self.assertEqual(v[-1], 0.0)
        status = self.status()
        self.assertGreater(status.release_updates, 0)
        self.assertIn("release done", status.events[-1])
        self.assertIsNone(status.release_request)
        # Continuous: per tick, q moves at most release_v_max dt (2 rad/s).
        self.assertLessEqual(np.max(np.abs(np.diff(q))), 2.0 * DT * (1 + 1e-9))

    def test_the_release_does_not_follow_the_joint_back_in(self):
        q, _ = self.run_release(0.37, comes_back_to=0.39)
        self.assertAlmostEqual(q[-1], 0.37, delta=1e-12)

    def test_no_tracking_after_the_window(self):
        self.TRACK = 0.0
        self.setUp()
        q, _ = self.run_release(0.37)
        self.assertAlmostEqual(q[-1], 0.4, delta=1e-12)  # the measurement at detection
        self.assertEqual(self.status().release_updates, 0)


class TestRefusals(LoopFixture):
    def test_bad_commands_are_refused_and_change_nothing(self):
        tip = "r2/left_leg/gripper/tip"
        bad = [
            (JointGoal({"r2/left_leg/joint9": 0.1}), "positions.*joint9"),
            (JointGoal({LEG[3]: 3.0}), r"positions\['r2/left_leg/joint3'\].*limits"),
            (JointGoal({LEG[0]: math.nan}), "positions.*finite"),
            (JointGoal({LEG[0]: 0.1}, v_max=0.0), "v_max"),
            (JointGoal({LEG[0]: 0.1}, a_max=-1.0), "a_max"),
            (JointGoal({LEG[0]: 0.1}, duration=-1.0), "duration"),
            (CartesianGoal((IkNode("r2/nowhere", RigidTransform()),), tuple(LEG)), "frame"),
            (CartesianGoal((IkNode(tip, RigidTransform()),), tuple(LEG), base="r2/x"), "base"),
            (CartesianGoal((IkNode(tip, RigidTransform(), ("q",)),), tuple(LEG)), "axes"),
            (BreadcrumbGoal((LEG[0],), (0.1, 0.2), ((0.1,),)), "positions has shape"),
            (BreadcrumbGoal((LEG[0],), (0.2, 0.1), ((0.1,), (0.2,))), "times"),
            (Plan(()), "steps"),
            (Plan((JointGoal({LEG[0]: 0.1}), JointGoal({}))), r"steps\[1\]"),
        ]
        self.monitor.submit_joint_goal(self.context, {LEG[0]: 0.2})
        self.advance(0.4)
        before_status, before_commands = self.status(), self.commands()
        for command, field in bad:
            with self.subTest(field=field), self.assertRaisesRegex(ValueError, field):
                self.monitor.submit(self.context, command)
        self.assertIs(self.status(), before_status)  # the state object was not replaced
        self.advance(0.42)
        np.testing.assert_array_less(before_commands[0][self.index[0]],
                                     self.commands()[0][self.index[0]])  # still going on

    def test_command_port_submits_once_and_records_refusals(self):
        port = self.diagram.get_input_port(self.command_port)
        good = MonitorCommand(1, JointGoal({LEG[2]: 0.1}, duration=0.5))
        port.FixValue(self.root, [good, MonitorCommand(2, JointGoal({LEG[2]: 9.0}))])
        q, _ = self.advance(1.5)
        status = self.status()
        self.assertEqual(len(status.goals), 1)  # the same list read 75 times: one goal
        self.assertEqual(status.goal(1).state, "done")
        self.assertTrue(any("command 2 refused" in e and "limits" in e for e in status.events))
        self.assertAlmostEqual(q[-1, self.index[2]], 0.1, delta=1e-12)


if __name__ == "__main__":
    unittest.main()
