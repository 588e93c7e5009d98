"""Bad input is refused with a clear error that names the field and the value, never a
traceback deep inside Drake, a hang, or silent acceptance.

Table-driven: each case is what a user would type (a command line, one changed line of a
station YAML, a Python call) and the text its error must contain.
"""

import contextlib
import dataclasses
import io
import math
import tempfile
import unittest
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from r2_drake import cli
from r2_drake.model import add_r2
from r2_drake.model.posture import set_link_angles
from r2_drake.multiloop import ImpedanceLoop
from r2_drake.multiloop.config import ImpedanceLoopConfig, load_multiloop_gains
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.plant.config import ElectricsConfig, PlantConfig, SensorConfig
from r2_drake.station import build_station, load_station_config
from r2_drake.station.config import RobotConfig, StationConfig
from r2_drake.station.supervisor import Supervisor, build_supervised_station
from r2_drake.station.world import World

COMMAND_LINES = [  # (argv, text the error names)
    ("climb --end-time nan", "--end-time: 'nan': must be a finite number"),
    ("climb --end-time inf", "--end-time: 'inf': must be a finite number"),
    ("climb --end-time -5", "--end-time: '-5': must be > 0"),
    ("climb --end-time soon", "--end-time: 'soon' is not a number"),
    ("climb --steps 0", "--steps: '0': must be >= 1"),
    ("climb --steps two", "--steps: 'two' is not a whole number"),
    ("climb --steps 4", "steps = 4; allowed 1..3 (handrail_1..handrail_3"),
    ("draw --laps 0", "--laps: '0': must be >= 1"),
    ("draw --laps 1.5", "--laps: '1.5' is not a whole number"),
    ("bench --sim-seconds inf", "--sim-seconds: 'inf': must be a finite number"),
    ("bench --sim-seconds 0", "--sim-seconds: '0': must be > 0"),
    ("bench --repeats 0", "--repeats: '0': must be >= 1"),
    ("bench --profile-seconds -1", "--profile-seconds: '-1': must be >= 0"),
    ("bench --variants arms", "--variants: invalid choice: 'arms'"),
    ("draw --params nope.yaml", "nope.yaml: no such file"),
    ("climb --params nope.yaml", "nope.yaml: no such file"),
    ("interact --params nope.yaml", "nope.yaml: no such file"),
    ("climb --config nope.yaml", "station config 'nope.yaml' not found"),
    ("draw --config nope.yaml", "station config 'nope.yaml' not found"),
    ("climb --out {file}", "--out: '{file}' is a file; give a folder"),
    ("render --out {file}", "--out: '{file}' is a file; give a folder"),
    ("model-info --variant arms", "--variant: invalid choice: 'arms'"),
    ("render --variant arms", "--variant: invalid choice: 'arms'"),
    ("export --format mjcf", "--format: invalid choice: 'mjcf'"),
    ("joint-bench --joint r2/bogus --tests current", "r2/bogus"),
    ("joint-bench --joint r2/left_leg/joint3 --tests spin", "spin"),
    ("climb --set robodyn_period", "--set 'robodyn_period': expected PATH=VALUE"),
    ("draw --set robot.wings=2", "robot.wings: unknown key 'wings'"),
    ("draw --set robodyn_period=fast", "robodyn_period = 'fast': expected float"),
    ("draw --set robodyn_period=.inf", "robodyn_period = inf: expected a finite number"),
    ("interact --set robot.gravity=moon", "robot.gravity = 'moon'"),
    ("climb --set plant.sensors.period=0.00025", "plant.sensors.period = 0.00025 s must be"),
    ("climb --set robot.initial_posture=3", "robot.initial_posture = 3"),
]

STATION_LINES = [  # (line of draw.yaml, its replacement, text the error names)
    ("robodyn_period: 0.02", "robodyn_period: .nan", "robodyn_period = nan: expected a finite"),
    ("robodyn_period: 0.02", "robodyn_period: .inf", "robodyn_period = inf: expected a finite"),
    ("robodyn_period: 0.02", "robodyn_period: 0.0203", "robodyn_period = 0.0203 s must be a "
                                                       "whole multiple"),
    ("robodyn_period: 0.02", "robodyn_period: fast", "robodyn_period = 'fast': expected float"),
    ("robodyn_period: 0.02", "robodyn_period: -0.02", "robodyn_period = -0.02; must be finite"),
    ("time_step: 0.0002", "time_step: 0", "plant.multibody.time_step = 0.0; must be finite"),
    ("discrete_contact_approximation: sap", "discrete_contact_approximation: soft",
     "plant.multibody.discrete_contact_approximation = 'soft'; allowed: ['tamsi'"),
    ("time_step: 0.0002", "time_stp: 0.0002", "plant.multibody.time_stp: unknown key"),
    ("discrete_contact_approximation: sap",
     "discrete_contact_approximation: sap\n    use_sampled_output_ports: false",
     "plant.multibody.use_sampled_output_ports = False; allowed: True"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nsimulator:\n  target_realtime_rate: x",
     "simulator.target_realtime_rate = 'x': expected float"),
    ("stanchion_pose: [0.0,", "stanchion_pose: [.nan,", "robot.stanchion_pose[0] = nan"),
    ("stanchion_pose: [0.0, 0.0, 1.5, 0.0, 3.141592653589793, 3.141592653589793]",
     "stanchion_pose: [0.0, 0.0, 1.5]", "robot.stanchion_pose = [0.0, 0.0, 1.5]"),
    ("variant: legs", "variant: arms", "robot.variant = 'arms'"),
    ("gravity: earth", "gravity: moon", "robot.gravity = 'moon'"),
    ("gravity: earth", "gravity: earth\n  wings: 2", "robot.wings: unknown key 'wings'"),
    ("plant:\n", "plant:\n  sensors:\n    deflection_noise: .inf\n",
     "plant.sensors.deflection_noise = inf: expected a finite"),
    ("plant:\n", "plant:\n  sensors:\n    period: 0.00025\n",
     "plant.sensors.period = 0.00025 s must be a whole multiple"),
    ("plant:\n", "plant:\n  sensors:\n    link_position_noise: -1.0\n",
     "plant.sensors.link_position_noise = -1.0; must be finite and >= 0"),
    ("robodyn_period: 0.02", "robodyn_period: 0.01\ngravity_scale:\n  period: 0.02",
     "gravity_scale.period = 0.02: every RoboDyn block runs at robodyn_period"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\ntrajectory_monitor:\n"
                                "  monitored_joints: [r2/bogus]",
     "trajectory_monitor.monitored_joints = ['r2/bogus']: the station sets them"),
]

STATION_LINES += [  # the faults list
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nfaults:\n  - {signal: torque, "
                                "joint: r2/left_leg/joint3, kind: nan}",
     "faults[0].signal = 'torque'; allowed: ['motor_velocity'"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nfaults:\n  - {signal: encoder, "
                                "joint: r2/left_leg/joint3, kind: offset}",
     "faults[0].kind = 'offset'; allowed for encoder: ['nan', 'zero', 'stuck', 'dropout']"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nfaults:\n  - {signal: encoder, "
                                "joint: r2/left_leg/joint3, kind: nan, start: -1}",
     "faults[0].start = -1.0; must be finite and >= 0"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nfaults:\n  - {signal: bridge, "
                                "joint: r2/left_leg/joint3, kind: nan}",
     "faults[0].kind = 'nan'; allowed for bridge: ['open', 'stuck']"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nfaults:\n  - {signal: "
                                "command_link, joint: r2/left_leg/joint3, kind: offset}",
     "faults[0].kind = 'offset'; allowed for command_link: ['nan', 'dropout']"),
]

STATION_BUILDS = [  # a draw.yaml line changed: refused when the station is built
    ("pen_gripper: r2/left_leg/gripper/tip", "pen_gripper: r2/bogus",
     "robot.pen_gripper = 'r2/bogus' is not a frame of the legs robot"),
    ("multiloop_gains: multiloop_gains.yaml", "multiloop_gains: nope.yaml",
     "nope.yaml: no such file"),
    ("robodyn_period: 0.02", "robodyn_period: 0.02\nfaults:\n  - {signal: encoder, "
                                "joint: r2/bogus, kind: nan}",
     "faults.0..joint = 'r2/bogus' is not a driven joint"),
    ("robodyn_period: 0.02", "robodyn_period: 0.03",
     r"multiloop_gains.yaml: leg.impedance.max_extrapolation = 0.025 s; must exceed "
     r"robodyn_period = 0.03 s"),
]


FAULT_JOINT = "r2/left_leg/joint3"
FAULT_API = [  # Supervisor.inject_fault(*args, **kwargs) on a running legs station
    (("bogus", FAULT_JOINT, "nan"), {}, "inject_fault.signal = 'bogus'; allowed: ["),
    ((3, FAULT_JOINT, "nan"), {}, "inject_fault.signal = 3; allowed: a string"),
    (("encoder", FAULT_JOINT, None), {}, "inject_fault.kind = None; allowed: a string"),
    (("encoder", FAULT_JOINT, "melt"), {},
     "inject_fault.kind = 'melt'; allowed for encoder: ['nan', 'zero', 'stuck', 'dropout']"),
    (("bridge", FAULT_JOINT, "nan"), {}, "inject_fault.kind = 'nan'; allowed for bridge: "
                                         "['open', 'stuck']"),
    (("encoder", "r2/bogus", "nan"), {},
     "inject_fault.joint = 'r2/bogus'; allowed for encoder: ['r2/"),
    (("load_cell", FAULT_JOINT, "nan"), {}, "inject_fault.joint = 'r2/left_leg/joint3': a "
                                            "load_cell fault names a load cell; allowed:"),
    (("load_cell", "r2/left_arm/forearm/jr3", "nan"), {},
     "inject_fault.joint = 'r2/left_arm/forearm/jr3'; allowed for load_cell: "
     "['r2/left_leg/ati', 'r2/right_leg/ati']"),
    (("encoder", FAULT_JOINT, "nan"), {"start": -1.0},
     "inject_fault.start = -1.0; must be finite and >= 0"),
    (("encoder", FAULT_JOINT, "nan"), {"start": "soon"},
     "inject_fault.start = 'soon'; allowed: a number"),
    (("encoder", FAULT_JOINT, "nan"), {"duration": math.nan},
     "inject_fault.duration = nan; must be finite and >= 0"),
    (("phase_current_a", FAULT_JOINT, "offset"), {"value": "big"},
     "inject_fault.value = 'big'; allowed: a number"),
    (("phase_current_a", FAULT_JOINT, "offset"), {"value": math.inf},
     "inject_fault.value = inf; must be finite"),
]


class BadInputTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self._tmp.cleanup)
        self.dir = Path(self._tmp.name)
        self.file = self.dir / "a_file.txt"
        self.file.write_text("not a folder")
        self.draw_yaml = (DIAGRAMS_DIR / "draw.yaml").read_text()

    def _cli_error(self, argv) -> str:
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            try:
                status = cli.main(argv)
            except SystemExit as exit_:  # argparse's refusal
                status = exit_.code
        self.assertEqual(status, 2, f"{argv}: accepted")
        return stderr.getvalue()

    def test_command_lines(self):
        for line, expected in COMMAND_LINES:
            line, expected = (s.replace("{file}", str(self.file)) for s in (line, expected))
            with self.subTest(line):
                error = self._cli_error(line.split() + (
                    [] if "--out" in line else ["--out", str(self.dir / "out")]))
                self.assertIn(expected, error)
                self.assertNotIn("Traceback", error)

    def _station_yaml(self, old, new) -> Path:
        self.assertIn(old, self.draw_yaml)
        path = self.dir / "station.yaml"
        path.write_text(self.draw_yaml.replace(old, new, 1))
        return path

    def test_station_yaml(self):
        for old, new, expected in STATION_LINES:
            with self.subTest(new):
                path = self._station_yaml(old, new)
                with self.assertRaises(ValueError) as caught:
                    load_station_config(path)
                self.assertIn(expected, str(caught.exception))
                self.assertIn(str(path), str(caught.exception))  # and the file

    def test_station_builds(self):
        for old, new, expected in STATION_BUILDS:
            with self.subTest(new):
                config = load_station_config(self._station_yaml(old, new))
                with self.assertRaisesRegex(ValueError, expected):
                    build_station(config)

    def test_gains_file_names_the_file_and_the_group(self):
        path = self.dir / "gains.yaml"
        for text, expected in (("leg: {torque: {kp: -80.0}}",
                                "leg.torque.kp = -80.0; must be finite and >= 0"),
                               ("wrist: {current: {trip_time: 0.0}}",
                                "wrist.current.trip_time = 0.0; must be finite and > 0")):
            with self.subTest(text):
                path.write_text(text)
                with self.assertRaises(ValueError) as caught:
                    load_multiloop_gains(path)
                self.assertIn(expected, str(caught.exception))
                self.assertIn(str(path), str(caught.exception))

    def test_python_configs(self):
        cases = [
            (lambda: SensorConfig(deflection_noise=math.inf).check(),
             "^deflection_noise = inf"),
            (lambda: SensorConfig(period=math.nan).check(), "^period = nan"),
            (lambda: SensorConfig(seed=-1).check(), "^seed = -1; must be >= 0"),
            (lambda: ElectricsConfig(period=math.inf).check(), "^period = inf"),
            (lambda: ElectricsConfig(viscous_friction_scale=math.nan).check(),
             "^viscous_friction_scale = nan"),
            (lambda: StationConfig(robot=RobotConfig(
                stanchion_pose=[math.nan, 0, 1.5, 0, 0, 0])).check(),
             r"robot.stanchion_pose = \[nan"),
            (lambda: StationConfig(robodyn_period=math.inf).check(), "robodyn_period = inf"),
            (lambda: StationConfig(plant=PlantConfig(sensors=SensorConfig(
                period=math.nan))).check(), "^plant.sensors.period = nan"),
            (lambda: ImpedanceLoop([ImpedanceLoopConfig()] * 2, [5.0, 0.0]),
             r"ImpedanceLoop: deceleration = \[5. 0.\]; allowed: 2 values"),
            (lambda: ImpedanceLoop([ImpedanceLoopConfig()] * 2, [5.0]),
             r"ImpedanceLoop: deceleration = \[5.\]; allowed: 2 values"),
        ]
        for call, expected in cases:
            with self.subTest(expected), self.assertRaisesRegex(ValueError, expected):
                call()

    def test_joint_angles(self):
        plant = MultibodyPlant(0.0)
        add_r2(plant, variant="legs", series_elastic=True)
        plant.Finalize()
        context = plant.CreateDefaultContext()
        for angles, expected in (
                ({"r2/left_leg/joint3": 10.0}, r"'r2/left_leg/joint3' is 10.0 rad; allowed: "
                                               r"its limits \["),
                ({"r2/left_leg/joint3": math.nan}, "is nan; it must be finite"),
                ({"r2/left_leg/joint9": 0.0}, "'r2/left_leg/joint9' is not a joint")):
            with self.subTest(angles), self.assertRaisesRegex(ValueError, expected):
                set_link_angles(plant, context, angles)

    def test_fault_api(self):
        config = dataclasses.replace(cost_bench_config("legs"), fault_injection=True)
        diagram, station = build_station(config)
        robot = World(station, station.simulator(diagram).get_mutable_context())
        for args, kwargs, expected in FAULT_API:
            with self.subTest(args=args, kwargs=kwargs), self.assertRaises(ValueError) as caught:
                robot.inject_fault(*args, **kwargs)
            self.assertIn(expected, str(caught.exception))
        self.assertEqual(robot.faults(), [])  # nothing refused was injected

    def test_cartesian_goal_needs_a_rotation(self):
        diagram, station, sender = build_supervised_station(load_station_config("interact.yaml"))
        robot = Supervisor(station, sender, diagram.CreateDefaultContext())
        stretched = RigidTransform(RotationMatrix(np.diag([1.0, 2.0, 1.0])), [0.5, 0.0, 0.0])
        with self.assertRaisesRegex(ValueError, "is not a rotation matrix"):
            robot.submit_cartesian_goal([("r2/left_palm", stretched)], ["r2/left_arm/joint0"])


if __name__ == "__main__":
    unittest.main()
