"""The payload (plant only, offloaded by ARGOS, checked inputs) and the campaign's counts."""

import types
import unittest

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from r2_drake.experiments import safety_counts
from r2_drake.experiments.harness import Series
from r2_drake.model.actuation import load_actuation
from r2_drake.station.config import load_station_config
from r2_drake.station.plant_side import add_multibody_side

PAYLOAD = "robot.payload={frame: r2/pelvis, mass: 10.0, size: [0.3, 0.2, 0.2]}"


class PayloadTest(unittest.TestCase):
    def test_payload_is_in_the_plant_and_offloaded(self):
        sides = [add_multibody_side(DiagramBuilder(), load_station_config("climb.yaml", o),
                                    load_actuation()) for o in ([], [PAYLOAD])]
        self.assertFalse(sides[0].plant.HasBodyNamed("r2/payload"))
        self.assertTrue(sides[1].plant.HasBodyNamed("r2/payload"))
        self.assertAlmostEqual(sides[1].offload.offload_force_n - sides[0].offload.offload_force_n,
                               10.0 * 9.81, delta=0.5)

    def test_bad_payload_is_named(self):
        for value, field in (("{frame: r2/nope, mass: 1.0}", "robot.payload.frame"),
                             ("{frame: r2/pelvis, mass: -1.0}", "robot.payload.mass"),
                             ("{frame: r2/pelvis, mass: 1.0, size: [0.1, 0, 0.1]}",
                              "robot.payload.size")):
            with self.assertRaisesRegex(ValueError, f"climb.yaml.*{field}"):
                load_station_config("climb.yaml", [f"robot.payload={value}"])


class SafetyCountsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.plant = add_multibody_side(DiagramBuilder(), load_station_config("climb.yaml"),
                                       load_actuation()).plant

    def harness(self, feedback, limit, state, names):
        series = {"feedback_torque": Series(np.arange(len(feedback)), feedback, names),
                  "torque_limit": Series(np.arange(len(limit)), limit, names),
                  "truth_plant_state": Series(np.arange(len(state)), state, ())}
        return types.SimpleNamespace(series=series.__getitem__,
                                     station=types.SimpleNamespace(plant=self.plant))

    def test_counts(self):
        joint = "r2/left_leg/joint1"
        motor = self.plant.GetJointByName(f"{joint}/motor")
        spring = self.plant.GetJointByName(f"{joint}/spring")
        upper = motor.position_upper_limits()[0]
        state = np.zeros((5, self.plant.num_multibody_states()))
        state[:, motor.position_start()] = upper  # motor at its stop
        state[:, spring.position_start()] = [0.0, 0.01, 0.0, 0.02, 0.02]  # link beyond twice
        harness = self.harness(np.array([[1.0], [20.0], [-19.99], [5.0], [np.nan]]),
                               np.full((5, 1), 20.0), state, (joint,))
        self.assertEqual(safety_counts.hardstop_crossings(harness), 2)
        self.assertEqual(safety_counts.feedback_limit_excesses(harness), 2)
        self.assertEqual(safety_counts.nonfinite_values(harness, ["feedback_torque"]), 1)


if __name__ == "__main__":
    unittest.main()
