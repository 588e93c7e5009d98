"""The joint bench's typed config: the plant it runs on, the test signals and the targets.

Loaded from `diagrams/joint_bench.yaml` (schema `JointBenchConfig`, units in the comments);
the reasons for the values are in models/README.md, "Plant electrics and sensors".
"""

import dataclasses

from r2_drake.config_paths import load_with_overrides
from r2_drake.errors import ConfigError, within
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.plant.config import PlantConfig
from r2_drake.yaml_config import load_typed

DEFAULT_JOINT_BENCH_FILE = DIAGRAMS_DIR / "joint_bench.yaml"


@dataclasses.dataclass
class BenchTargets:
    current_rise_time: float = 0.001  # s, 10-90 % of a current step
    current_overshoot_pct: float = 10.0  # % of the step
    # the friction-caused part of the velocity rms error (over the plant without friction)
    # with / without the friction feedforward: the feedforward removes at least half of it
    friction_error_ratio: float = 0.5


@dataclasses.dataclass
class ExcitationConfig:
    """`r2-sim joint-bench --excite`: the segments that expose each drive figure (why each is
    there: models/README.md, "Identification"). A multisine's components have Schroeder
    phases and are scaled so the sum peaks at the stated fraction; each segment fades in
    (sin^2) over `fade` from the drive at rest."""

    fade: float = 0.1  # s
    current_duration: float = 0.25  # s, current loop alone, link free
    current_peak_fraction: float = 0.3  # of the group's current_limit, about the holding current
    current_frequencies: list[float] = dataclasses.field(
        default_factory=lambda: [40.0, 90.0, 170.0, 310.0, 530.0, 870.0])  # Hz
    free_duration: float = 1.5  # s, velocity + current loops, link free
    free_peak_fraction: float = 0.4  # of the motor speed limit N v_max
    free_frequencies: list[float] = dataclasses.field(
        default_factory=lambda: [0.7, 1.9, 4.3, 7.1, 11.3, 17.9, 27.1])  # Hz
    locked_duration: float = 0.8  # s, velocity + current loops, link clamped
    locked_frequency: float = 2.0  # Hz, one motor-speed sine
    locked_deflection_fraction: float = 0.3  # of torque_limit / spring_stiffness (nominal)

    def check(self) -> None:
        """ValueError naming the field unless every time, fraction and frequency is > 0."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            values = value if isinstance(value, list) else [value]
            if not values or not all(v > 0 for v in values):
                raise ConfigError(f"excitation.{field.name} = {value}; must be > 0 "
                                  "(a list: not empty, every entry > 0)")
        for name in ("current", "free", "locked"):
            if not getattr(self, f"{name}_duration") > self.fade:
                raise ConfigError(f"excitation.{name}_duration = "
                                  f"{getattr(self, f'{name}_duration')} s; must exceed "
                                  f"excitation.fade = {self.fade} s")


@dataclasses.dataclass
class JointBenchConfig:
    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)
    targets: BenchTargets = dataclasses.field(default_factory=BenchTargets)
    posture: dict[str, float] = dataclasses.field(default_factory=dict)  # rad, other joints
    settle: float = 0.3  # s, held still before each measurement starts
    current_step_fraction: float = 0.25  # of the group's current_limit
    current_window: float = 0.01  # s, measured after the current step
    velocity_amplitude_fraction: float = 0.3  # of the velocity limit (a motor-speed sine)
    velocity_frequency: float = 1.0  # Hz
    velocity_duration: float = 1.0  # s, measured after the fade-in
    natural_frequency: float = 2.0  # Hz, impedance tests: k = I (2 pi f)^2
    hold_damping_ratio: float = 0.7  # zeta of the sweep and stiffness tests
    step_damping_ratio: float = 0.4  # zeta commanded in the step test
    sweep_start: float = 1.0  # Hz
    sweep_stop: float = 80.0  # Hz
    sweep_duration: float = 2.5  # s
    sweep_amplitude_fraction: float = 0.05  # of the group's torque_limit
    stiffness_deflection: float = 0.05  # rad, expected deflection under the test load
    stiffness_hold: float = 1.2  # s, per load direction (the last 0.1 s are averaged)
    step_size: float = 0.05  # rad
    step_duration: float = 1.2  # s
    limit_torque_fraction: float = 0.2  # feedback torque limit / group torque_limit
    hardstop_start_offset: float = 0.3  # rad inside the upper limit, at the start
    hardstop_command_offset: float = 0.2  # rad beyond the upper limit, commanded
    hardstop_duration: float = 1.2  # s
    latency_impulse_fraction: float = 0.05  # of torque_limit, on the link for one tick
    position_step: float = 0.1  # rad, rigid joints
    position_duration: float = 1.0  # s
    # An actuation overlay file applied to the plant and the controllers alike (a calibrated
    # drive, as a station's robot.actuation_overlay); plant.actuation_overlay: the plant alone.
    actuation_overlay: str = ""
    excitation: ExcitationConfig = dataclasses.field(default_factory=ExcitationConfig)

    def check(self) -> None:
        """ValueError naming the field unless every time, size and fraction is positive."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.type is float and not value > 0:
                raise ConfigError(f"JointBenchConfig.{field.name} = {value}; must be > 0")
        if not self.sweep_stop > self.sweep_start:
            raise ConfigError(f"JointBenchConfig.sweep_stop = {self.sweep_stop} must exceed "
                              f"sweep_start = {self.sweep_start}")
        self.excitation.check()
        within("plant.electrics", self.plant.electrics.check)
        within("plant.sensors", self.plant.sensors.check)


def load_joint_bench_config(filename=DEFAULT_JOINT_BENCH_FILE,
                            overrides=()) -> JointBenchConfig:
    """The joint bench config of `filename` with each "PATH=VALUE" of `overrides` set on top."""
    if overrides:
        return load_with_overrides(JointBenchConfig, filename, overrides)
    config = load_typed(JointBenchConfig, filename=filename)
    config.check()
    return config
