"""The station starts at rest (`r2_drake/station/rest.py`): on the draw's start the springs
already carry the posture's load, which is what RoboDyn's model says it is, and nothing sags."""

import unittest

import numpy as np

from r2_drake.model.posture import link_angles
from r2_drake.station import build_station, load_station_config


class TestStartAtRest(unittest.TestCase):
    def test_springs_carry_the_load_at_the_posture(self):
        diagram, station = build_station(load_station_config("draw.yaml"))
        simulator = station.simulator(diagram)
        context = simulator.get_context()
        plant = station.plant
        angles = link_angles(plant, plant.GetMyContextFromRoot(context), station.side.r2)
        for name, angle in station.config.robot.initial_posture.items():
            self.assertAlmostEqual(angles[name], angle, places=12, msg=name)  # links kept
        sensors = station.chain("series_elastic").sensors.linear

        def measured(port):
            return port.Eval(port.get_system().GetMyContextFromRoot(context))

        model = station.robodyn.inverse_dynamics
        model_context = model.GetMyContextFromRoot(context)
        expected = (model.get_gravity_torque_output_port().Eval(model_context)
                    + model.get_feedforward_torque_output_port().Eval(model_context))
        self.assertGreater(np.abs(expected).max(), 10.0)  # N m: the posture loads the legs
        # Within the pen's weight (0.2 N m at most, not in RoboDyn's model).
        np.testing.assert_allclose(measured(sensors.torque_measured), expected, atol=0.3)
        start = measured(sensors.position_measured).copy()
        simulator.AdvanceTo(0.05)
        # No sag: undeflected springs let the loaded links drop by tau / k (0.01 rad).
        moved = measured(sensors.position_measured) - start
        self.assertLess(np.abs(moved).max(), 1e-4)


if __name__ == "__main__":
    unittest.main()
