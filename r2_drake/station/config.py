"""StationConfig: one typed YAML document describes a whole R2 diagram (`diagrams/*.yaml`).

RoboDyn's components all run at `robodyn_period` (50 Hz by default, a config value so a user
can compare with a faster brainstem): their periods are derived from it, so a YAML section
(or `--set`) that states one is refused rather than silently overridden.
"""

import dataclasses
import math
from pathlib import Path

from pydrake.common.yaml import yaml_load
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import SimulatorConfig

from r2_drake.config_paths import load_with_overrides
from r2_drake.errors import ConfigError, within
from r2_drake.model.gravity import GRAVITY_MODES
from r2_drake.model.obstacle import ObstacleConfig
from r2_drake.model.payload import PayloadConfig
from r2_drake.model.variants import VARIANTS
from r2_drake.model.world import WorldConfig
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.plant.config import PlantConfig, check_multibody
from r2_drake.plant.fault_injector import FaultConfig
from r2_drake.robodyn.dynamics.desired_dynamics import DesiredDynamicsParams
from r2_drake.robodyn.dynamics.dynamics_commands import DynamicsTargets
from r2_drake.robodyn.dynamics.gravity_scale import GravityScaleParams
from r2_drake.robodyn.dynamics.inverse_dynamics import InverseDynamicsParams
from r2_drake.robodyn.dynamics.torque_limits import TorqueLimitsParams
from r2_drake.robodyn.kinematics.manager import TrajectoryManagerParams
from r2_drake.robodyn.kinematics.monitor import TrajectoryMonitorParams
from r2_drake.robodyn.rigid_models import R2_BASES
from r2_drake.yaml_config import load_checked

DRIVE_COMMANDS = ("robodyn", "external")


@dataclasses.dataclass
class RobotConfig:
    variant: str = "legs"  # "full", "no_hands" or "legs"
    # RoboDyn's initial base; on a floating robot also the gripper that holds `initial_grasp`.
    base_frame: str = "r2/left_leg/gripper/tip"
    floating: bool = True  # False: base_frame welded to the world at `stanchion_pose`
    # [x, y, z (m), roll, pitch, yaw (rad)] of base_frame when welded
    stanchion_pose: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 1.5, 0.0, 3.141592653589793, 3.141592653589793])
    gravity: str = "argos"  # "earth", "zero" or "argos"
    initial_grasp: str = "handrail_1"  # grasp target the base gripper holds at t = 0; "": none
    # Link angles (rad) by source joint name at t = 0; unnamed joints start at 0.
    initial_posture: dict[str, float] = dataclasses.field(default_factory=dict)
    # Gripper tip frame holding a whiteboard pen (r2_drake/model/pen.py); "": no pen.
    pen_gripper: str = ""
    # A load welded to a link in the plant only, unknown to the controllers; None: none.
    payload: PayloadConfig | None = None
    # An actuation overlay file (r2_drake.model.actuation_overlay) applied to the plant and
    # the controllers' model alike (a calibrated robot); "": none.
    actuation_overlay: str = ""

    def stanchion_transform(self) -> RigidTransform:
        """X_W_base of a welded robot: `stanchion_pose` as a transform."""
        pose = self.stanchion_pose
        return RigidTransform(RollPitchYaw(pose[3:]), pose[:3])


@dataclasses.dataclass
class StationConfig:
    name: str = "r2_station"
    robodyn_period: float = 0.02  # s, every RoboDyn component's period (50 Hz)
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    world: WorldConfig = dataclasses.field(default_factory=WorldConfig)
    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)  # multibody, electrics,
    # sensors; the multibody plant's time_step is the drivers' 5 kHz tick
    simulator: SimulatorConfig = dataclasses.field(default_factory=SimulatorConfig)
    multiloop_gains: str = "multiloop_gains.yaml"  # file name in diagrams/
    # Who sends the drives their 50 Hz packet: "robodyn" (RoboDyn inside the station, its
    # commands the station's inputs) or "external" (no RoboDyn: the packet is the station's
    # inputs, for a controller of the caller's own; `drive_packet.PACKET`)
    drive_commands: str = "robodyn"
    dynamics_targets: DynamicsTargets = dataclasses.field(default_factory=DynamicsTargets)
    desired_dynamics: DesiredDynamicsParams = dataclasses.field(
        default_factory=DesiredDynamicsParams)
    torque_limits: TorqueLimitsParams = dataclasses.field(default_factory=TorqueLimitsParams)
    gravity_scale: GravityScaleParams = dataclasses.field(default_factory=GravityScaleParams)
    inverse_dynamics: InverseDynamicsParams = dataclasses.field(
        default_factory=InverseDynamicsParams)
    trajectory_manager: TrajectoryManagerParams = dataclasses.field(
        default_factory=TrajectoryManagerParams)
    trajectory_monitor: TrajectoryMonitorParams = dataclasses.field(
        default_factory=TrajectoryMonitorParams)
    obstacle: ObstacleConfig | None = None  # a person's forearm and tap (interact); None: none
    # Sensor faults injected between the plant's sensors and the drives (plant/fault_injector)
    faults: list[FaultConfig] = dataclasses.field(default_factory=list)
    # true: a FaultInjector on every drive signal and the load cells, so that faults can be
    # injected while the simulation runs (World.inject_fault); each is one more Python
    # call per vector and tick, so off unless wanted
    fault_injection: bool = False

    def check(self) -> None:
        """ConfigError naming the field path a user writes in YAML (`world.handrails[2]`) for
        values the schema cannot rule out by type; the checks that need the built model
        (frame and joint names) run when the station is built."""
        check_multibody(self.plant.multibody)
        if not (self.robodyn_period > 0 and math.isfinite(self.robodyn_period)):
            raise ConfigError(f"robodyn_period = {self.robodyn_period}; must be finite and > 0 "
                              "(s)")
        within("plant.electrics", self.plant.electrics.check)
        within("plant.sensors", self.plant.sensors.check)
        self.plant.camera.check()
        self.plant.grasp.check()
        for field, period in (("robodyn_period", self.robodyn_period),
                              ("plant.electrics.period", self.plant.electrics.period),
                              ("plant.sensors.period", self.plant.sensors.period)):
            ratio = period / self.plant.multibody.time_step
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ConfigError(f"{field} = {period} s must be a whole multiple of "
                                  f"plant.multibody.time_step = {self.plant.multibody.time_step}"
                                  " s")
        if self.trajectory_monitor.monitored_joints:
            raise ConfigError(f"trajectory_monitor.monitored_joints = "
                              f"{self.trajectory_monitor.monitored_joints}: the station sets "
                              "them (its series-elastic joints); remove the field")
        if self.drive_commands not in DRIVE_COMMANDS:
            raise ConfigError(f"drive_commands = {self.drive_commands!r}; allowed: "
                              f"{list(DRIVE_COMMANDS)}")
        if self.robot.variant not in VARIANTS:
            raise ConfigError(f"robot.variant = {self.robot.variant!r}; allowed: {list(VARIANTS)}")
        if self.robot.gravity not in GRAVITY_MODES:
            raise ConfigError(f"robot.gravity = {self.robot.gravity!r}; "
                              f"allowed: {list(GRAVITY_MODES)}")
        pose = self.robot.stanchion_pose
        if len(pose) != 6 or not all(math.isfinite(v) for v in pose):
            raise ConfigError(f"robot.stanchion_pose = {pose}; expected [x, y, z (m), roll, "
                              "pitch, yaw (rad)], finite")
        robot = self.robot
        if robot.floating and robot.initial_grasp not in ("", *self.world.grasp_targets()):
            raise ConfigError(f"robot.initial_grasp = {robot.initial_grasp!r}; allowed: \"\" or "
                              f"one of the world's grasp targets {self.world.grasp_targets()}")
        if self.robot.payload is not None:
            self.robot.payload.check(self.robot.variant)
        if self.obstacle is not None:
            self.obstacle.check()
        for i, fault in enumerate(self.faults):
            fault.check(f"faults[{i}]")
        for name in _ROBODYN_PARTS:
            period = getattr(self, name).period
            if period not in (self.robodyn_period, _DEFAULT_PERIOD):
                raise _period_refusal(f"{name}.period = {period} s differs from "
                                      f"robodyn_period = {self.robodyn_period} s")
        within("world", self.world.check)
        within("dynamics_targets", self.dynamics_targets.check)
        bases = tuple(dict.fromkeys((robot.base_frame, *R2_BASES)))  # the station's models'
        within("inverse_dynamics", lambda: self.inverse_dynamics.check(bases))
        for name in _ROBODYN_PARTS:
            if name != "inverse_dynamics":
                within(name, getattr(self, name).check)

    def robodyn(self, name: str):
        """RoboDyn component `name`'s params with the station's period."""
        return dataclasses.replace(getattr(self, name), period=self.robodyn_period)


_ROBODYN_PARTS = ("desired_dynamics", "torque_limits", "gravity_scale", "inverse_dynamics",
                  "trajectory_manager", "trajectory_monitor")
_DEFAULT_PERIOD = 0.02


def _period_refusal(where: str) -> ConfigError:
    """The one rule for a RoboDyn block's period, wherever it is written (a YAML section,
    `--set`, a config built in code): they all run at robodyn_period."""
    return ConfigError(f"{where}: every RoboDyn block runs at robodyn_period; remove it and "
                       "set robodyn_period")


def load_station_config(filename: str | Path, overrides=()) -> StationConfig:
    """Load a station YAML (a bare name is looked up in diagrams/), with `--set PATH=VALUE`
    overrides on top; unknown keys are refused with the file named, bad values with the
    field named."""
    path = Path(filename)
    if not path.exists() and (DIAGRAMS_DIR / path).exists():
        path = DIAGRAMS_DIR / path
    if not path.exists():
        raise ConfigError(f"station config {str(filename)!r} not found (nor in {DIAGRAMS_DIR})")
    try:
        document = yaml_load(filename=str(path))
    except RuntimeError as error:
        raise ConfigError(f"{path}: {error}") from error
    for name in _ROBODYN_PARTS:
        section = document.get(name) if isinstance(document, dict) else None
        if isinstance(section, dict) and "period" in section:
            raise _period_refusal(f"{path}: {name}.period = {section['period']}")
    for item in overrides:
        if item.partition("=")[0] in {f"{name}.period" for name in _ROBODYN_PARTS}:
            raise _period_refusal(f"--set {item!r}")
    if overrides:
        return load_with_overrides(StationConfig, path, overrides)
    return load_checked(StationConfig, path)
