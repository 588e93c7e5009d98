"""The Python fault API: `World.inject_fault` / `clear_faults` on a running station
(a few ms of the cost bench's legs station). Its bad arguments: `test_bad_inputs.FAULT_API`."""

import dataclasses
import unittest

import numpy as np

from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.station import build_station
from r2_drake.station.world import World

JOINT = "r2/left_leg/joint3"


def running(fault_injection=True):
    """(simulator, station, world) of the legs station, faults injectable or not."""
    config = dataclasses.replace(cost_bench_config("legs"), fault_injection=fault_injection)
    diagram, station = build_station(config)
    simulator = station.simulator(diagram)
    return simulator, station, World(station, simulator.get_mutable_context())


class FaultApiTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.simulator, cls.station, cls.robot = running()

    def test_inject_then_clear(self):
        """A NaN deflection injected at 2 ms faults that drive (non-finite input, code 2) at
        its first tick, no other; cleared, the injector reads healthy again (the drive's
        fault stays latched)."""
        robot, simulator = self.robot, self.simulator
        simulator.AdvanceTo(0.002)
        fault = robot.inject_fault("spring_deflection", JOINT, "nan")
        self.assertEqual(robot.faults(), [fault])
        self.assertEqual(fault.start, 0.002)
        simulator.AdvanceTo(0.004)
        faults = self.station.read_named(robot.root_context, "joint_fault")
        self.assertEqual(faults[JOINT], 2.0)
        self.assertEqual(sum(v != 0.0 for v in faults.values()), 1)
        robot.clear_faults()
        self.assertEqual(robot.faults(), [])
        simulator.AdvanceTo(0.006)
        self.assertTrue(np.isfinite(self.station.read(robot.root_context, "torque_measured")).all())
        self.assertEqual(self.station.read_named(robot.root_context, "joint_fault")[JOINT],
                         2.0)  # latched

    def test_a_start_before_now_is_refused(self):
        self.simulator.AdvanceTo(max(self.robot.time, 0.002))
        with self.assertRaisesRegex(ValueError, "inject_fault.start = 0.001 s; allowed: >= "
                                                "the time now"):
            self.robot.inject_fault("encoder", JOINT, "nan", start=0.001)

    def test_a_station_without_injectors_says_how_to_get_them(self):
        _, _, robot = running(fault_injection=False)
        with self.assertRaisesRegex(ValueError, "build the station with `fault_injection: "
                                                "true`"):
            robot.inject_fault("encoder", JOINT, "nan")


if __name__ == "__main__":
    unittest.main()
