"""Typed configs of the plant side: Drake's `MultibodyPlantConfig` (time step, contact
model), the electrics and the sensors (values: models/README.md, "Plant electrics and
sensors").

`ElectricsConfig` sets how the plant's TRUTH departs from the actuation config the
controllers believe (friction mismatch) and the Coulomb smoothing; `SensorConfig` sets each
sensor's resolution, noise and seed. All load with
`r2_drake.yaml_config.load_typed`.
"""

import dataclasses
import math

from pydrake.multibody.plant import MultibodyPlantConfig

from r2_drake.errors import ConfigError

# What MultibodyPlant accepts (its config's strings); checked here, where the field is known.
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
DISCRETE_CONTACT_APPROXIMATIONS = ("tamsi", "sap", "similar", "lagged")


def default_multibody() -> MultibodyPlantConfig:
    """The discrete 5 kHz plant (the drivers' rate) with SAP contact."""
    return MultibodyPlantConfig(time_step=0.0002, discrete_contact_approximation="sap")


def check_multibody(config: MultibodyPlantConfig, where: str = "plant.multibody") -> None:
    """ValueError naming the field for what would otherwise fail inside Drake (the station's
    controllers are discrete, so the plant is too)."""
    if not (config.time_step > 0 and math.isfinite(config.time_step)):
        raise ConfigError(f"{where}.time_step = {config.time_step}; must be finite and > 0 (s, "
                          "the plant is discrete)")
    if not config.use_sampled_output_ports:
        raise ConfigError(f"{where}.use_sampled_output_ports = False; allowed: True (the plant "
                          "then steps in an unrestricted update, in the same phase as the "
                          "Multi-Loop loops and the windings: r2_drake/multiloop/__init__.py)")
    for field, allowed in (("contact_model", CONTACT_MODELS),
                           ("discrete_contact_approximation", DISCRETE_CONTACT_APPROXIMATIONS)):
        if getattr(config, field) not in allowed:
            raise ConfigError(f"{where}.{field} = {getattr(config, field)!r}; allowed: "
                              f"{list(allowed)}")
    for field in ("penetration_allowance", "stiction_tolerance", "sap_near_rigid_threshold"):
        value = getattr(config, field)
        if not (value >= 0 and math.isfinite(value)):
            raise ConfigError(f"{where}.{field} = {value}; must be finite and >= 0")


@dataclasses.dataclass
class ElectricsConfig:
    period: float = 0.0002  # s, the bridge PWM/latch period (= the discrete plant's time step)
    coulomb_friction_scale: float = 1.0  # plant Coulomb friction / actuation.yaml's (mismatch)
    viscous_friction_scale: float = 1.0  # plant viscous friction / actuation.yaml's (mismatch)
    coulomb_velocity_scale: float = 0.5  # rad/s, motor side: width of the tanh Coulomb model

    def check(self) -> None:
        """ValueError naming the field (relative to plant.electrics) unless every value is in
        range (the YAML loader assigns fields one by one, so the systems call this rather
        than __post_init__)."""
        for name in ("period", "coulomb_velocity_scale"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ConfigError(f"{name} = {getattr(self, name)}; must be finite and > 0")
        for name in ("coulomb_friction_scale", "viscous_friction_scale"):
            if not (getattr(self, name) >= 0 and math.isfinite(getattr(self, name))):
                raise ConfigError(f"{name} = {getattr(self, name)}; must be finite and >= 0")


@dataclasses.dataclass
class SensorConfig:
    """Resolution 0 means not quantised; noise is a standard deviation, 0 means none."""

    period: float = 0.0002  # s, the drivers' sample period (a new noise sample per period)
    seed: int = 0  # base seed of every sensor's noise stream (each sensor offsets it)
    encoder_quantised: bool = True  # motor angle in whole counts (actuation.yaml's counts/rev)
    motor_velocity_noise: float = 0.0  # rad/s, motor side
    link_position_resolution: float = 0.0  # rad, joint side (absolute link encoder)
    link_position_noise: float = 0.0  # rad
    link_velocity_noise: float = 0.0  # rad/s
    deflection_resolution: float = 0.0  # rad, spring deflection encoder
    deflection_noise: float = 0.0  # rad
    phase_current_resolution: float = 0.0  # A, bridge current ADC step
    phase_current_noise: float = 0.0  # A

    def check(self) -> None:
        """ValueError naming the field unless every value is in range."""
        if not (self.period > 0 and math.isfinite(self.period)):
            raise ConfigError(f"period = {self.period}; must be finite and > 0")
        if self.seed < 0:  # numpy's generators take no negative seed
            raise ConfigError(f"seed = {self.seed}; must be >= 0")
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.type is float and not (value >= 0 and math.isfinite(value)):
                raise ConfigError(f"{field.name} = {value}; must be finite and >= 0")


@dataclasses.dataclass
class CameraConfig:
    """The end-effector camera in each leg gripper (`end_effector_camera.py`): it finds the
    nearest handrail in view and reports its grasp frame in the tip frame."""

    frame_rate: float = 20.0  # Hz, a new frame every 1 / frame_rate
    latency: float = 0.05  # s, capture to output: a whole number of frames (0: none)
    noise: float = 0.001  # m, standard deviation per axis of one frame's translation
    rotation_noise: float = 0.0  # rad, per axis, of one frame's rotation
    bias: list[float] = dataclasses.field(
        default_factory=lambda: [0.002, -0.001, 0.0])  # m, in the tip frame, every frame
    range: float = 1.0  # m, the farthest handrail it sees (from the tip)
    field_of_view: float = 1.1  # rad, half-angle of its view cone about the tip's +z axis
    setback: float = 0.1  # m, the camera behind the tip along -z (in the gripper's palm)
    seed: int = 0  # of its noise, added to plant.sensors.seed

    def check(self) -> None:
        """ValueError naming the field unless every value is in range."""
        for name in ("frame_rate", "range", "field_of_view"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ConfigError(f"plant.camera.{name} = {value}; must be finite and > 0")
        for name in ("latency", "noise", "rotation_noise", "setback"):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise ConfigError(f"plant.camera.{name} = {value}; must be finite and >= 0")
        frames = self.latency * self.frame_rate
        if abs(frames - round(frames)) > 1e-9:
            raise ConfigError(f"plant.camera.latency = {self.latency} s; must be a whole number "
                              f"of frames (1 / frame_rate = {1.0 / self.frame_rate} s)")
        if not self.field_of_view <= math.pi:
            raise ConfigError(f"plant.camera.field_of_view = {self.field_of_view} rad; allowed "
                              "(0, pi]")
        if self.seed < 0:
            raise ConfigError(f"plant.camera.seed = {self.seed}; must be >= 0")
        if len(self.bias) != 3 or not all(math.isfinite(b) for b in self.bias):
            raise ConfigError(f"plant.camera.bias = {self.bias}; expected [x, y, z] (m), finite")


@dataclasses.dataclass
class GraspLatchConfig:
    """The grip's physics (`grasp_latch.py`): when the closing jaws pull a bar in, lock and
    let go."""

    capture_radius: float = 0.015  # m, the closing jaws draw in a bar this close to the tip
    seat_tolerance: float = 0.001  # m, the grip locks once the tip is this close to the bar
    # rad, the jaws begin to close on a bar below this angle (c = 0; the climb opens them to
    # 0.5, clear of it)
    jaw_open: float = 0.45
    jaw_contact: float = 0.04  # rad, the plates on the bar (c = 1)
    latch_angle: float = 0.06  # rad, the grip locks at or below this jaw angle
    release_angle: float = 0.09  # rad, the grip lets go above this jaw angle

    def check(self) -> None:
        """ValueError naming the field unless every value is in range."""
        for name in ("capture_radius", "seat_tolerance"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ConfigError(f"plant.grasp.{name} = {value}; must be finite and > 0")
        if not (self.jaw_contact < self.latch_angle < self.release_angle < self.jaw_open):
            raise ConfigError(
                f"plant.grasp: jaw_contact {self.jaw_contact} < latch_angle "
                f"{self.latch_angle} < release_angle {self.release_angle} < jaw_open "
                f"{self.jaw_open} (rad) must hold")


@dataclasses.dataclass
class PlantConfig:
    multibody: MultibodyPlantConfig = dataclasses.field(default_factory=default_multibody)
    electrics: ElectricsConfig = dataclasses.field(default_factory=ElectricsConfig)
    sensors: SensorConfig = dataclasses.field(default_factory=SensorConfig)
    camera: CameraConfig = dataclasses.field(default_factory=CameraConfig)
    grasp: GraspLatchConfig = dataclasses.field(default_factory=GraspLatchConfig)
    # An actuation overlay file (r2_drake.model.actuation_overlay) applied to the plant
    # alone: the true drives differ from the controllers' model; "": none.
    actuation_overlay: str = ""
