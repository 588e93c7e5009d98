"""Actuation overlays: one joint's figures on top of its group, on the plant alone or on the
plant and the controllers, and bad files refused with the file and the field named."""

import tempfile
import unittest
from pathlib import Path

from pydrake.multibody.tree import ForceElementIndex, RevoluteSpring

from r2_drake.joint_bench import measurements
from r2_drake.joint_bench.config import load_joint_bench_config
from r2_drake.joint_bench.stand import stand_joint
from r2_drake.model.actuation import load_actuation
from r2_drake.model.actuation_overlay import load_overlay, overlaid, write_overlay
from r2_drake.multiloop import load_multiloop_gains
from r2_drake.station.builder import build_station
from r2_drake.station.config import load_station_config

LEG, OTHER = "r2/left_leg/joint3", "r2/left_leg/joint2"


class OverlayTest(unittest.TestCase):
    def setUp(self):
        self.folder = tempfile.TemporaryDirectory()
        self.addCleanup(self.folder.cleanup)
        self.actuation = load_actuation()

    def write(self, text: str) -> Path:
        path = Path(self.folder.name) / "overlay.yaml"
        path.write_text(text)
        return path

    def test_figures_apply_to_one_joint_of_the_group(self):
        path = write_overlay(Path(self.folder.name) / "o.yaml",
                             {LEG: {"spring_stiffness": 5400.0, "coulomb_friction": 0.026}})
        truth, model = overlaid(self.actuation, plant=str(path))
        self.assertEqual(truth.group_of(LEG).spring_stiffness, 5400.0)
        self.assertEqual(truth.group_of(LEG).coulomb_friction, 0.026)
        self.assertEqual(truth.group_of(LEG).resistance, self.actuation.group_of(LEG).resistance)
        self.assertEqual(truth.group_of(OTHER), self.actuation.group_of(OTHER))
        self.assertEqual(truth.group_name_of(LEG), "leg")  # gains still by group
        self.assertIs(model, self.actuation)  # plant-only: the controllers keep nominal

    def test_robot_overlay_reaches_both_and_plant_overlay_wins_on_the_plant(self):
        robot = write_overlay(Path(self.folder.name) / "r.yaml",
                              {LEG: {"spring_stiffness": 5000.0, "resistance": 0.3}})
        plant = write_overlay(Path(self.folder.name) / "p.yaml", {LEG: {"resistance": 0.27}})
        truth, model = overlaid(self.actuation, robot=str(robot), plant=str(plant))
        self.assertEqual(model.group_of(LEG).resistance, 0.3)
        self.assertEqual(truth.group_of(LEG).resistance, 0.27)
        self.assertEqual(truth.group_of(LEG).spring_stiffness, 5000.0)

    def test_no_overlay_is_the_same_config(self):
        truth, model = overlaid(self.actuation)
        self.assertIs(truth, self.actuation)
        self.assertIs(model, self.actuation)

    def test_bad_files_name_the_file_and_field(self):
        cases = {
            "joints: {r2/left_leg/joint9: {resistance: 0.3}}": "unknown joint",
            f"joints: {{{LEG}: {{resistence: 0.3}}}}": "joints.r2/left_leg/joint3.resistence",
            f"joints: {{{LEG}: {{resistance: -1.0}}}}": "resistance = -1.0; must be > 0",
            f"joints: {{{LEG}: {{spring_stiffness: 0.0}}}}": "spring_stiffness = 0.0",
            f"joints: {{{LEG}: {{pole_pairs: 2.5}}}}": "must be a whole number",
            f"joints: {{{LEG}: {{series_elastic: 0.0}}}}": "unknown figure",
            f"joints: {{{LEG}: {{resistance: .nan}}}}": "finite",
            "joint: {}": "unknown key 'joint'",
        }
        for text, expected in cases.items():
            with self.subTest(text=text), self.assertRaises(ValueError) as raised:
                path = self.write(text)
                overlaid(self.actuation, plant=str(path))
            self.assertIn(expected, str(raised.exception))
            self.assertIn(str(path), str(raised.exception))
            self.assertIn("plant.actuation_overlay", str(raised.exception))
        with self.assertRaisesRegex(ValueError, "no such file"):
            load_overlay(Path(self.folder.name) / "missing.yaml", self.actuation)

    def test_bench_plant_gets_the_overlay_and_the_loops_keep_nominal(self):
        path = write_overlay(Path(self.folder.name) / "o.yaml",
                             {LEG: {"spring_stiffness": 5400.0, "rotor_inertia": 7e-5}})
        config = load_joint_bench_config(overrides=[f"plant.actuation_overlay={path}"])
        truth, model = overlaid(self.actuation, plant=config.plant.actuation_overlay)
        stand = stand_joint(LEG, actuation=truth)
        bench = measurements.Bench(
            stand=stand, gains=load_multiloop_gains().for_groups(["leg"])[0],
            actuation=truth, config=config, model_group=model.group_of(LEG))
        diagram = bench.diagram("current", {"current_desired": [0.0]})
        plant = diagram.plant
        actuator = plant.get_joint_actuator(plant.GetJointActuatorByName(LEG).index())
        self.assertEqual(actuator.default_rotor_inertia(), 7e-5)
        springs = [plant.get_force_element(ForceElementIndex(i))
                   for i in range(plant.num_force_elements())]
        stiffness = [f.default_stiffness() for f in springs if isinstance(f, RevoluteSpring)]
        self.assertEqual(stiffness, [5400.0])
        self.assertEqual(diagram.model_group.spring_stiffness, 6000.0)
        self.assertEqual(diagram.model_group.rotor_inertia, 6e-5)

    def test_station_plant_alone_or_plant_and_controllers(self):
        path = write_overlay(Path(self.folder.name) / "o.yaml", {LEG: {"rotor_inertia": 7e-5}})
        for field, controllers in (("plant", 6e-5), ("robot", 7e-5)):
            with self.subTest(field=field):
                config = load_station_config("climb.yaml", [f"{field}.actuation_overlay={path}"])
                _, station = build_station(config)
                plant = station.plant
                actuator = plant.get_joint_actuator(plant.GetJointActuatorByName(LEG).index())
                self.assertEqual(actuator.default_rotor_inertia(), 7e-5)
                chain = station.chain("series_elastic")
                model = chain.actuators.rotor_inertia[chain.joint_names.index(LEG)]
                self.assertEqual(model, controllers)

    def test_station_refuses_a_bad_overlay_naming_the_field(self):
        path = self.write("joints: {r2/left_leg/joint3: {inductance: 0.0}}")
        config = load_station_config("climb.yaml", [f"robot.actuation_overlay={path}"])
        with self.assertRaisesRegex(ValueError, "robot.actuation_overlay.*inductance = 0.0"):
            build_station(config)


if __name__ == "__main__":
    unittest.main()
