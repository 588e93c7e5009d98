"""The phase-current check (fault 3) holds in fault-free moves without help from a filter.

The check predicts each tick's current from its last estimate, the voltage the bridge held
over the tick (clipped at the bus) and the motor speed the winding saw then: the same sample
the plant's winding stepped from, so a healthy prediction is off by the sensors' resolution
and noise only. The golden trace's hard leg move (both legs' joint1 released by the monitor
at their feedback limit) with the legs' torque command unfiltered and the bench's noisy
sensors drives the leg windings to their current limit with the bridge saturated at the
bus: no drive may trip or fall back to sensorless.
"""

import dataclasses
import tempfile
import unittest
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from r2_drake.model.actuation import load_actuation
from r2_drake.multiloop import load_multiloop_gains
from tests.golden_trace import CASES, NOISY_SENSORS, run


class PhaseCheckTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        gains = load_multiloop_gains()
        leg = gains.leg
        unfiltered = dataclasses.replace(gains, leg=dataclasses.replace(
            leg, impedance=dataclasses.replace(leg.impedance, filter_time_constant=0.0)))
        legs = next(case for case in CASES if case.variant == "legs")
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "gains.yaml"
            path.write_text(yaml_dump_typed(unfiltered))
            cls.trace = run(dataclasses.replace(legs, sensors=NOISY_SENSORS),
                            multiloop_gains=str(path))
        actuation = load_actuation()
        cls.legs = [i for i, name in enumerate(cls.trace["actuators"]) if "_leg/joint" in name]
        cls.group = actuation.group_of(cls.trace["actuators"][cls.legs[0]])

    def test_the_move_reaches_the_current_limit_with_the_bridge_saturated(self):
        current = np.abs(self.trace["motor_current"][:, self.legs])
        voltage = np.abs(self.trace["bridge_voltage"][:, self.legs])
        self.assertGreaterEqual(current.max(), 0.999 * self.group.current_limit)
        self.assertTrue(np.any(voltage >= self.group.bus_voltage))

    def test_no_drive_trips_or_runs_sensorless(self):
        np.testing.assert_array_equal(self.trace["joint_fault"], 0.0)


if __name__ == "__main__":
    unittest.main()
