"""The cost bench's `no_hands` station (bench.yaml: stanchion, legs hanging, Earth gravity, stiff
impedance, 15 N m feedback limit, no damping cap) holding still after a small leg move must not
limit-cycle.

Started at rest the legs stay quiet either way; any kick (here a 0.02 rad, 0.4 s goal on
joints 1, 3, 5 of both legs, which the monitor lets finish) used to throw them into a 70 Hz
limit cycle at the feedback limit that never ended: the damping sized on M_jj (650 N m s/rad
on a hanging hip) acts through the torque loop's rate feedforward, and the legs' 400 rad/s
velocity loop lagged it (left joint0 12.8 N m std, 63 % of the samples saturated). With the
legs' velocity loop at 2000 rad/s and their impedance filter at 10 ms (multiloop_gains.yaml;
models/README.md, "Multi-Loop gains") the largest leg feedback std after the move is about
0.01 N m."""

import unittest

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.station import add_station
from r2_drake.station.command_sender import add_command_sender
from r2_drake.station.supervisor import Supervisor

KICK = {f"r2/{side}_leg/joint{j}": 0.02 * sign
        for side, sign in (("left", 1.0), ("right", -1.0)) for j in (1, 3, 5)}  # rad
KICK_SECONDS = 0.4  # s, the move's duration
SIM_SECONDS = 1.0  # s
JUDGED_AFTER = 0.6  # s: holding still, 0.2 s after the move
MAX_RATIO = 0.1  # of the torque limit: holding still needs little feedback
MAX_STD = 0.5  # N m, feedback torque std per joint


class HoldStillTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        config = cost_bench_config("no_hands")
        builder = DiagramBuilder()
        station = add_station(builder, config)
        sender = add_command_sender(builder, station)
        step = config.plant.multibody.time_step
        sinks = {name: LogVectorOutput(station.port(name), builder, step)
                 for name in ("feedback_torque", "torque_limit")}
        simulator = station.simulator(builder.Build())
        context = simulator.get_mutable_context()
        supervisor = Supervisor(station, sender, context)
        goal = supervisor.submit_offset_goal(KICK, KICK_SECONDS)
        simulator.AdvanceTo(SIM_SECONDS)
        cls.goal_state = supervisor.goal(goal).state
        logs = {name: sink.FindLog(context) for name, sink in sinks.items()}
        late = logs["feedback_torque"].sample_times() > JUDGED_AFTER
        cls.names = station.columns("feedback_torque")
        cls.feedback = logs["feedback_torque"].data()[:, late]
        cls.limit = logs["torque_limit"].data()[:, late]

    def test_the_move_finished_and_the_limits_are_the_config_s(self):
        self.assertEqual(self.goal_state, "done")
        np.testing.assert_allclose(self.limit, 15.0)

    def test_no_joint_limit_cycles(self):
        for i, name in enumerate(self.names):
            with self.subTest(joint=name):
                ratio = np.max(np.abs(self.feedback[i]) / self.limit[i])
                self.assertLess(ratio, MAX_RATIO)
                self.assertLess(np.std(self.feedback[i]), MAX_STD)


if __name__ == "__main__":
    unittest.main()
