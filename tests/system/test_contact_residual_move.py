"""The torque residual on interact.yaml's station: a 0.9 rad shoulder move in 2 s
(`r2/left_arm/joint1` from -1.5 to -0.6) must finish in free space and be stopped by the
residual when it runs into the person's forearm.

The free-space run is the station without its `obstacle`; the contact run keeps it: the
forearm enters the arm's path at 0.8 s and the upper arm reaches it at about 1 s (the README's
script example is this move: without the person it finishes, with it the residual stops it).
At 50 Hz the free run's largest residual was 2.3 N m (left joint1, the start of the move) with the
diagonal inertia correction, 1.8 N m with the full M_SS one, against the 7.5 N m threshold."""

import dataclasses
import unittest

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from r2_drake.station import add_station, load_station_config
from r2_drake.station.command_sender import add_command_sender
from r2_drake.station.supervisor import Supervisor

JOINT, TARGET, DURATION = "r2/left_arm/joint1", -0.6, 2.0  # rad (from -1.5), s
END = 2.6  # s: the move (2.3 s under interact.yaml's trapezoid limits) and a margin
LATENCY = 0.06  # s, the interact experiment's detection-latency target


def run_move(with_obstacle: bool) -> dict:
    """The move on interact.yaml's station; per RoboDyn tick: residuals, contact force."""
    config = load_station_config("interact.yaml")
    if not with_obstacle:
        config = dataclasses.replace(config, obstacle=None)
    builder = DiagramBuilder()
    station = add_station(builder, config)
    sender = add_command_sender(builder, station)
    simulator = station.simulator(builder.Build())
    context = simulator.get_mutable_context()
    robot = Supervisor(station, sender, context)
    goal = robot.submit_joint_goal({JOINT: TARGET}, duration=DURATION)
    monitored = [i for i, name in enumerate(station.columns("contact_residual"))
                 if name.startswith(tuple(config.trajectory_monitor.residual_limbs))]
    times, residual, force = [], [], []
    while not robot.goal_finished(goal) and context.get_time() < END:
        simulator.AdvanceTo(context.get_time() + config.robodyn_period)
        times.append(context.get_time())
        residual.append(np.max(np.abs(robot.read("contact_residual")[monitored])))
        if with_obstacle:
            force.append(np.linalg.norm(station.read(context, "truth_obstacle_contact_force")[:3]))
    return {"record": robot.goal(goal), "times": np.array(times),
            "residual": np.array(residual), "force": np.array(force),
            "threshold": config.trajectory_monitor.residual_ratio
            * config.dynamics_targets.torque_limit}


class ContactResidualMoveTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.free = run_move(with_obstacle=False)
        cls.contact = run_move(with_obstacle=True)

    def test_free_space_move_finishes_under_the_threshold(self):
        self.assertEqual(self.free["record"].state, "done", self.free["record"].message)
        self.assertLess(self.free["residual"].max(), self.free["threshold"])

    def test_the_forearm_trips_the_residual_after_first_contact(self):
        run = self.contact
        self.assertEqual(run["record"].state, "interrupted")
        self.assertIn("torque residual", run["record"].message)
        touching = run["times"][run["force"] > 0.0]
        self.assertGreater(touching.size, 0, "the arm never touched the forearm")
        stopped = run["record"].finished
        self.assertGreaterEqual(stopped, touching[0] - 1e-9)
        self.assertLessEqual(stopped - touching[0], LATENCY)


if __name__ == "__main__":
    unittest.main()
