"""The drive groups' damping cap (`max_damping` in models/r2/actuation.yaml) bounds every
station's Desired Dynamics on the group's joints, whatever the station's YAML says."""

import dataclasses
import tempfile
import unittest
from pathlib import Path

from r2_drake.model.actuation import DEFAULT_ACTUATION_FILE, load_actuation
from r2_drake.robodyn.rigid_models import build_r2_rigid_models
from r2_drake.station import load_station_config
from r2_drake.station.brainstem import desired_dynamics_params


class DriveDampingCapTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.actuation = load_actuation()
        cls.joints = list(build_r2_rigid_models("no_hands", actuation=cls.actuation)
                          .series_elastic_joint_names())
        cls.leg_cap = cls.actuation.groups["leg"].max_damping

    def caps(self, config):
        params = desired_dynamics_params(config, self.joints, self.actuation)
        return dict(zip(self.joints, params.max_damping, strict=True))

    def test_a_station_without_a_cap_gets_the_legs_own(self):
        config = load_station_config("interact.yaml")
        self.assertEqual(config.desired_dynamics.max_damping, [1.0e5])  # the schema default
        for name, cap in self.caps(config).items():
            with self.subTest(joint=name):
                self.assertEqual(cap, self.leg_cap if "_leg/" in name else 1.0e5)

    def test_a_lower_station_cap_is_kept_a_higher_one_lowered(self):
        config = load_station_config("interact.yaml")
        for station, leg in ((40.0, 40.0), (100.0, self.leg_cap)):
            dynamics = dataclasses.replace(config.desired_dynamics, max_damping=[station])
            caps = self.caps(dataclasses.replace(config, desired_dynamics=dynamics))
            self.assertEqual(caps["r2/left_leg/joint0"], leg)
            self.assertEqual(caps["r2/waist/joint0"], station)

    def test_a_non_positive_cap_is_refused_naming_the_group(self):
        text = DEFAULT_ACTUATION_FILE.read_text().replace(
            "max_damping: 60.0", "max_damping: 0.0")
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "actuation.yaml"
            path.write_text(text)
            with self.assertRaisesRegex(ValueError, r"groups\.leg\.max_damping = 0\.0"):
                load_actuation(path)


if __name__ == "__main__":
    unittest.main()
