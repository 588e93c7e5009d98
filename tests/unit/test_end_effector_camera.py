"""The end-effector camera: what each leg gripper sees of the handrails, against the truth."""

import dataclasses
import unittest

import numpy as np

from r2_drake.plant.config import CameraConfig
from r2_drake.station import load_station_config
from r2_drake.station.supervisor import build_supervised_station
from r2_drake.station.world import World

LEFT, RIGHT = "r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip"


def frames_at(seconds: float, camera: CameraConfig):
    """(frames by camera and field, World) of the climb station at rest after `seconds`."""
    config = load_station_config("climb.yaml")
    config = dataclasses.replace(config, plant=dataclasses.replace(config.plant, camera=camera))
    diagram, station, _ = build_supervised_station(config)
    simulator = station.simulator(diagram)
    simulator.AdvanceTo(seconds)
    context = simulator.get_mutable_context()
    return station.read_named(context, "end_effector_camera"), World(station, context)


def pose(frames, tip):
    return np.array([frames[f"{tip}/{axis}"] for axis in ("x", "y", "z")])


class EndEffectorCameraTest(unittest.TestCase):
    def test_an_ideal_camera_reads_the_truth(self):
        # A wide view: the right tip (the zero posture's leg hangs sideways) sees one too.
        frames, world = frames_at(0.12, CameraConfig(noise=0.0, bias=[0.0, 0.0, 0.0],
                                                     field_of_view=1.6))
        for tip in (LEFT, RIGHT):
            with self.subTest(tip=tip):
                self.assertEqual(frames[f"{tip}/valid"], 1.0)
                rail = f"handrail_{int(frames[f'{tip}/target'])}"
                X_TG = world.frame_pose(tip).inverse() @ world.grasp_target_pose(rail)
                # The welded left tip is still; the hanging right leg still sways (mm).
                np.testing.assert_allclose(pose(frames, tip), X_TG.translation(),
                                           atol=1e-6 if tip == LEFT else 5e-3)
                # The latest frame out is the one captured `latency` (0.05 s) before now.
                self.assertAlmostEqual(frames[f"{tip}/captured"], 0.05, places=9)
        self.assertEqual(frames[f"{LEFT}/target"], 0.0)  # the held handrail_0, under the tip

    def test_out_of_view(self):
        """The right tip's nearest rail lies beside it, 90 degrees off its axis."""
        frames, _ = frames_at(0.06, CameraConfig())
        self.assertEqual(frames[f"{LEFT}/valid"], 1.0)
        self.assertEqual(frames[f"{RIGHT}/valid"], 0.0)

    def test_bias_and_noise(self):
        camera = CameraConfig(noise=0.001, bias=[0.002, -0.001, 0.0], seed=3)
        noisy, _ = frames_at(0.12, camera)
        ideal, _ = frames_at(0.12, CameraConfig(noise=0.0, bias=[0.0, 0.0, 0.0]))
        error = pose(noisy, LEFT) - pose(ideal, LEFT) - camera.bias
        self.assertTrue(0.0 < np.abs(error).max() < 5 * camera.noise, error)

    def test_nothing_in_range(self):
        frames, _ = frames_at(0.06, CameraConfig(range=0.01))
        self.assertEqual(frames[f"{RIGHT}/valid"], 0.0)
        self.assertEqual(pose(frames, RIGHT).tolist(), [0.0, 0.0, 0.0])

    def test_bad_config_names_the_field(self):
        with self.assertRaisesRegex(ValueError, r"plant.camera.latency = 0.03 s; must be a "
                                                "whole number of frames"):
            CameraConfig(latency=0.03).check()
        with self.assertRaisesRegex(ValueError, r"plant.camera.field_of_view = 4.0 rad"):
            CameraConfig(field_of_view=4.0).check()


if __name__ == "__main__":
    unittest.main()
