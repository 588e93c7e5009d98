"""The draw experiment: pen model, configs, metric helpers, and one short lap of the full
station (one 20 x 15 mm rectangle, about 4.5 s of simulated time; the diagram runs at roughly
0.1x real time, so the run is built once in setUpClass, about 40 s of CPU)."""

import dataclasses
import json
import tempfile
import unittest
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from r2_drake.experiments.draw import check_setup, run
from r2_drake.experiments.draw_analysis import (
    distance_to_outline,
    holdable_force,
    rectangle_corners,
)
from r2_drake.experiments.draw_params import DrawParams, load_draw_params
from r2_drake.io.mcap_log import read_messages
from r2_drake.io.meshcat_recording import animation_keyframes, sets_camera
from r2_drake.model import add_r2
from r2_drake.model.pen import PEN_MODEL, PEN_TIP_FRAME, PenConfig, add_pen
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.station import build_station, load_station_config

TOPICS = ("/joint_states", "/commands", "/torques", "/gains", "/motor_currents", "/monitor",
          "/transforms", "/pen", "/faults")


class PenTest(unittest.TestCase):
    def _plant(self):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=2e-4)
        r2 = add_r2(plant, variant="legs")
        return plant, scene_graph, r2

    def test_tip_frame_and_collision(self):
        plant, scene_graph, r2 = self._plant()
        config = PenConfig()
        instance = add_pen(plant, plant.GetFrameByName("r2/left_leg/gripper/tip", r2), config)
        plant.Finalize()
        context = plant.CreateDefaultContext()
        X_GT = plant.GetFrameByName(PEN_TIP_FRAME).CalcPose(
            context, plant.GetFrameByName("r2/left_leg/gripper/tip", r2))
        np.testing.assert_allclose(X_GT.translation(), [0, 0, config.protrusion], atol=1e-12)
        body = plant.GetBodyByName("pen", instance)
        self.assertAlmostEqual(body.default_mass(), config.mass)
        (tip,) = plant.GetCollisionGeometriesForBody(body)
        # SAP uses the relaxation time, not the Hunt-Crossley dissipation: it must be set.
        props = scene_graph.model_inspector().GetProximityProperties(tip)
        self.assertEqual(props.GetProperty("material", "relaxation_time"),
                         config.relaxation_time)

    def test_bad_values_named(self):
        plant, _, r2 = self._plant()
        frame = plant.GetFrameByName("r2/left_leg/gripper/tip", r2)
        with self.assertRaisesRegex(ValueError, "pen.radius"):
            add_pen(plant, frame, PenConfig(radius=-0.01))
        with self.assertRaisesRegex(ValueError, "pen.protrusion"):
            add_pen(plant, frame, PenConfig(protrusion=0.2))
        plant.Finalize()
        with self.assertRaisesRegex(ValueError, "finalized"):
            add_pen(plant, frame)


class AnalysisTest(unittest.TestCase):
    def test_distance_to_outline(self):
        corners = rectangle_corners([0.0, 0.0], [0.2, 0.1])
        points = np.array([[0.0, 0.0], [0.1, 0.0], [0.15, 0.0], [0.12, 0.07], [0.0, -0.05]])
        np.testing.assert_allclose(distance_to_outline(points, corners),
                                   [0.05, 0.0, 0.05, np.hypot(0.02, 0.02), 0.0], atol=1e-12)

    def test_holdable_force_against_a_direction_sweep(self):
        rng = np.random.default_rng(7)
        A, tau = rng.normal(size=(7, 2)) * 0.4, rng.uniform(10, 40, size=7)
        theta = np.linspace(0, np.pi, 200001)
        U = np.stack([np.cos(theta), np.sin(theta)])
        F = np.min(tau[:, None] / np.abs(A @ U), axis=0)  # independent: brute force
        largest, smallest = holdable_force(A, tau)
        # The sweep samples the polygon's boundary: it can only fall short of its vertex.
        self.assertLessEqual(F.max(), largest * (1 + 1e-12))
        self.assertAlmostEqual(largest, F.max(), delta=1e-4 * largest)
        self.assertAlmostEqual(smallest, F.min(), delta=1e-6 * smallest)
        self.assertEqual(holdable_force(np.array([[1.0, 0.0], [2.0, 0.0]]),
                                        np.array([1.0, 1.0]))[0], float("inf"))


class FrictionTest(unittest.TestCase):
    def test_the_nominal_coefficient_is_the_plants_default(self):
        """The script's friction coefficient (a parameter: the nominal figure) is what the
        default plant's pen and board materials give, as Drake combines them (2 a b /
        (a + b) of the dynamic coefficients), to its three digits."""
        _, station = build_station(load_station_config("draw.yaml"))
        plant, inspector = station.plant, station.scene_graph.model_inspector()

        def mu(instance):
            (body,) = [plant.get_body(i) for i in plant.GetBodyIndices(instance)
                       if plant.GetCollisionGeometriesForBody(plant.get_body(i))]
            (geometry, *_) = plant.GetCollisionGeometriesForBody(body)
            return inspector.GetProximityProperties(geometry).GetProperty(
                "material", "coulomb_friction").dynamic_friction()

        a = mu(plant.GetModelInstanceByName(PEN_MODEL))
        b = mu(plant.GetModelInstanceByName(station.world.whiteboard))
        self.assertAlmostEqual(DrawParams().friction_coefficient, 2 * a * b / (a + b),
                               delta=5e-4)


class DrawConfigTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self._tmp.cleanup)

    def _write(self, text: str) -> Path:
        path = Path(self._tmp.name) / "station.yaml"
        path.write_text(text)
        return path

    def test_default_config(self):
        config = load_station_config("draw.yaml")
        self.assertEqual(config.robot.pen_gripper, "r2/left_leg/gripper/tip")
        self.assertFalse(config.robot.floating)
        self.assertEqual(config.robot.gravity, "earth")
        self.assertEqual(len(config.world.whiteboard), 6)
        self.assertEqual(config.dynamics_targets.gravity_scale, 1.0)
        check_setup(config)

    def test_bad_station_config_names_the_field(self):
        base = (DIAGRAMS_DIR / "draw.yaml").read_text()
        with self.assertRaisesRegex(ValueError, "pen_grip"):
            load_station_config(self._write(base.replace("pen_gripper:", "pen_grip:")))
        with self.assertRaisesRegex(ValueError, "robodyn_period"):
            load_station_config(self._write(base.replace("robodyn_period: 0.02",
                                                         "robodyn_period: -0.02")))
        config = load_station_config("draw.yaml")
        with self.assertRaisesRegex(ValueError, "laps = 0; must be an integer >= 1"):
            DrawParams(laps=0).check()
        no_pen = dataclasses.replace(config, robot=dataclasses.replace(config.robot,
                                                                       pen_gripper=""))
        with self.assertRaisesRegex(ValueError, "pen_gripper"):
            check_setup(no_pen)
        no_press = dataclasses.replace(config, inverse_dynamics=dataclasses.replace(
            config.inverse_dynamics, contact_frame=""))
        with self.assertRaisesRegex(ValueError, "contact_frame"):
            check_setup(no_press)

    def test_bad_params_name_the_field(self):
        with self.assertRaisesRegex(ValueError, "size"):
            DrawParams(size=[0.1, -0.1]).check()
        with self.assertRaisesRegex(ValueError, "press_force"):
            DrawParams(press_force=-1.0).check()
        with self.assertRaisesRegex(ValueError, "sides"):
            load_draw_params(self._write("sides: 4\n"))

    def test_wrong_type_names_the_field(self):
        base = (DIAGRAMS_DIR / "draw.yaml").read_text()
        with self.assertRaisesRegex(ValueError, "robodyn_period"):
            load_station_config(self._write(base.replace("robodyn_period: 0.02",
                                                         "robodyn_period: fast")))
        with self.assertRaisesRegex(ValueError, "press_force"):
            load_draw_params(self._write("press_force: hard\n"))


class DrawRunTest(unittest.TestCase):
    """One lap of a 20 x 15 mm rectangle with the default station config."""

    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="test_draw_")
        cls.addClassCleanup(cls._tmp.cleanup)
        cls.out = Path(cls._tmp.name)
        cls.params = DrawParams(size=[0.02, 0.015], approach_distance=0.01, laps=1)
        cls.result = run(config=load_station_config("draw.yaml"), out=cls.out,
                         params=cls.params)
        cls.metrics = {k: m.value for k, m in cls.result.metrics.items()}

    def test_one_lap_drawn_within_targets(self):
        self.assertEqual(self.result.message, "")
        self.assertEqual(self.result.script.laps_done, 1)
        self.assertLessEqual(self.metrics["rms_path_error_m"], self.params.rms_path_error_target)
        self.assertLessEqual(self.metrics["max_path_error_m"], self.params.max_path_error_target)
        self.assertGreater(self.metrics["mean_contact_force_n"], self.params.contact_threshold)
        self.assertLess(self.metrics["max_feedback_torque_ratio"], 1.0)  # 1: saturated

    def test_pen_stays_on_the_board(self):
        """The pen lands, settles and stays in contact. It needs the whiteboard's contact
        material (whiteboard.sdf: relaxation time 0, a rigid melamine face; the felt tip
        carries the compliance): with SceneGraph's default 0.1 s, which SAP sums over the
        pair, the contact damping k tau = 2e4 N/m x 0.1 s is a wall of mud that throws the
        pen off again (about 57 % contact, micro-bounces near 60 Hz)."""
        self.assertLess(self.metrics["settle_wait_s"], self.params.settle_timeout)
        self.assertGreaterEqual(self.metrics["contact_fraction"],
                                self.params.contact_fraction_target)

    def test_the_press_is_the_commanded_force_without_an_offset(self):
        """The pen presses with about press_force (fed forward, the board's compliance and
        the integrator take the rest) and sits where it is commanded in the board plane: the
        press as a position 8 mm behind the face drew 4.2 mm rms (6.0 max) off this
        rectangle."""
        self.assertAlmostEqual(self.metrics["mean_contact_force_n"], self.params.press_force,
                               delta=0.1 * self.params.press_force)
        self.assertLessEqual(self.metrics["rms_path_error_m"], 0.5e-3)
        self.assertLess(self.metrics["max_feedback_torque_ratio_drawing"], 0.2)
        # The board's friction fed forward along each side: the tip does not trail the
        # command into the corners (1.0 mm max, 0.36 mm rms on this lap without it).
        self.assertLessEqual(self.metrics["max_path_error_m"], 0.5e-3)

    def test_stop_force_is_resistible(self):
        stop, weakest = self.metrics["stop_force_n"], self.metrics["stop_force_weakest_n"]
        self.assertTrue(0.0 < weakest <= stop, (weakest, stop))
        self.assertLessEqual(stop, self.params.stop_force_target)

    def test_outputs(self):
        summary = json.loads((self.out / "summary.json").read_text())
        self.assertEqual(summary["run"]["joint_faults"], {})  # no drive tripped
        for key in ("laps", "rms_path_error_m", "max_path_error_m", "max_feedback_torque_ratio",
                    "stop_force_n", "robodyn_rate_hz", "real_time_factor", "sim_time_s"):
            self.assertIn(key, summary["metrics"])
        self.assertEqual(summary["metrics"]["robodyn_rate_hz"]["value"], 50.0)
        contents = read_messages(self.out / "draw.mcap")
        self.assertTrue(contents.complete)
        for topic in TOPICS:
            self.assertGreater(len(contents.topic(topic)), 10, topic)
        html = (self.out / "draw.html").read_text()
        self.assertGreater(animation_keyframes(html), 100)  # the recorded run, not a still
        self.assertIn("<title>draw: ", html)  # names the experiment
        self.assertTrue(sets_camera(html))  # opens framed on the robot, not the default
        for name in ("pen_path", "path_error", "tracking_error", "feedback_torque", "gains",
                     "pen_contact_force"):
            self.assertGreater((self.out / f"{name}.png").stat().st_size, 1000, name)


if __name__ == "__main__":
    unittest.main()
