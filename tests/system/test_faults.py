"""Injected sensor faults (the station YAML's `faults:`) never crash a run or reach the plant
as NaN; the drive that sees an implausible reading opens its bridge and says so, and the
Trajectory Monitor sees it."""

import dataclasses
import unittest

import numpy as np

from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.plant.fault_injector import FaultConfig
from r2_drake.station import build_station

JOINT = "r2/left_leg/joint3"


def run_with(*faults: FaultConfig, seconds: float = 0.15):
    """The cost bench's legs station holding its posture, with `faults`; returns (station,
    root context) at the end."""
    config = dataclasses.replace(cost_bench_config("legs"), faults=list(faults))
    diagram, station = build_station(config)
    simulator = station.simulator(diagram)
    simulator.AdvanceTo(seconds)
    return station, simulator.get_context()


def joint_faults(station, context) -> dict[str, float]:
    return station.read_named(context, "joint_fault")


class FaultTest(unittest.TestCase):
    def test_nan_deflection_opens_that_bridge_only(self):
        station, context = run_with(FaultConfig("spring_deflection", JOINT, "nan", start=0.05))
        state = station.plant.GetPositionsAndVelocities(station.plant.GetMyContextFromRoot(
            context))
        self.assertTrue(np.isfinite(state).all())  # the NaN never reached the plant
        faults = joint_faults(station, context)
        self.assertEqual(faults[JOINT], 2.0)  # implausible input, latched
        self.assertEqual(sum(v != 0.0 for v in faults.values()), 1, faults)
        self.assertEqual(station.read_named(context, "bridge_voltage")[JOINT], 0.0)

    def test_every_kind_runs_without_nan_in_the_plant(self):
        for fault in (FaultConfig("motor_velocity", JOINT, "nan", start=0.05),
                      FaultConfig("phase_current_a", JOINT, "nan", start=0.05),
                      FaultConfig("link_position", JOINT, "stuck", start=0.05),
                      FaultConfig("encoder", JOINT, "zero", start=0.05, duration=0.05),
                      FaultConfig("phase_current_a", JOINT, "zero", start=0.05),
                      FaultConfig("motor_velocity", JOINT, "spike", start=0.05, value=2000.0),
                      FaultConfig("link_velocity", JOINT, "noise", start=0.05, value=0.5),
                      FaultConfig("spring_deflection", JOINT, "offset", start=0.05,
                                  value=0.002),
                      FaultConfig("phase_current_b", JOINT, "gain", start=0.05, value=0.5)):
            with self.subTest(signal=fault.signal, kind=fault.kind):
                station, context = run_with(fault, seconds=0.1)
                state = station.plant.GetPositionsAndVelocities(
                    station.plant.GetMyContextFromRoot(context))
                self.assertTrue(np.isfinite(state).all())

    def test_a_disagreeing_sensor_opens_the_bridge_and_the_monitor_sees_it(self):
        """A spring-deflection reading 2 mrad off: the encoder no longer equals link plus
        deflection (code 5), that bridge opens (no voltage, bridge_open), the others drive
        on, and the Trajectory Monitor records the fault."""
        station, context = run_with(FaultConfig("spring_deflection", JOINT, "offset",
                                                start=0.05, value=0.002), seconds=0.1)
        faults = joint_faults(station, context)
        self.assertEqual(faults[JOINT], 5.0)
        self.assertEqual(sum(v != 0.0 for v in faults.values()), 1, faults)
        bridge_open = station.read_named(context, "bridge_open")
        self.assertEqual(list(bridge_open.values()).count(1.0), 1)
        self.assertEqual(bridge_open[JOINT], 1.0)
        self.assertEqual(station.port("monitor_status").Eval(
            station.diagram.GetMyContextFromRoot(context)).joint_faults, (JOINT,))

    def test_a_stuck_bridge_trips_and_its_power_is_cut(self):
        """A bridge stuck at +48 V: the over-current trip (code 1) opens the bridge power,
        which overrides the stuck stage, and the winding current dies."""
        station, context = run_with(FaultConfig("bridge", JOINT, "stuck", start=0.05,
                                                value=48.0), seconds=0.06)
        self.assertEqual(joint_faults(station, context)[JOINT], 1.0)
        self.assertEqual(station.read_named(context, "truth_motor_current")[JOINT], 0.0)

    def test_a_fault_on_another_joint_is_refused(self):
        with self.assertRaisesRegex(ValueError, r"faults\[0\].joint = 'r2/left_arm/joint0' is "
                                                 "not a driven joint of the legs robot"):
            run_with(FaultConfig("link_position", "r2/left_arm/joint0", "nan"))


if __name__ == "__main__":
    unittest.main()
