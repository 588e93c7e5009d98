"""Typed configs of the plant-side electrics and sensors (values: models/README.md,
"Plant electrics and sensors").

`ElectricsConfig` sets how the plant's TRUTH departs from the actuation config the
controllers believe (friction mismatch) and the Coulomb smoothing; `SensorConfig` sets each
sensor's resolution, noise and seed. Both are frozen dataclasses loadable with
`r2_drake.yaml_config.load_typed`.
"""

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class ElectricsConfig:
    period: float = 0.0002  # s, the bridge PWM/latch period (= the discrete plant's time step)
    coulomb_friction_scale: float = 1.0  # plant Coulomb friction / actuation.yaml's (mismatch)
    viscous_friction_scale: float = 1.0  # plant viscous friction / actuation.yaml's (mismatch)
    coulomb_velocity_scale: float = 0.5  # rad/s, motor side: width of the tanh Coulomb model

    def check(self) -> None:
        """ValueError naming the field unless every value is in range (the YAML loader
        assigns fields one by one, so the systems call this rather than __post_init__)."""
        for name in ("period", "coulomb_velocity_scale"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"ElectricsConfig.{name} = {getattr(self, name)}; must be "
                                 "finite and > 0")
        for name in ("coulomb_friction_scale", "viscous_friction_scale"):
            if not (getattr(self, name) >= 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"ElectricsConfig.{name} = {getattr(self, name)}; must be "
                                 "finite and >= 0")


@dataclasses.dataclass(frozen=True)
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
            raise ValueError(f"SensorConfig.period = {self.period}; must be finite and > 0")
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.type is float and not (value >= 0 and math.isfinite(value)):
                raise ValueError(f"SensorConfig.{field.name} = {value}; must be finite and >= 0")


@dataclasses.dataclass(frozen=True)
class PlantConfig:
    electrics: ElectricsConfig = dataclasses.field(default_factory=ElectricsConfig)
    sensors: SensorConfig = dataclasses.field(default_factory=SensorConfig)
