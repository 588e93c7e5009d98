"""What one drive group's drivers read: the motor encoder, the phase-current sensor and the
signals linear in the plant state (`add_linear_sensors`). The station (one group per
Multi-Loop chain) and the joint bench's stand (one joint) wire them here, so that the bench
measures the drivers the station runs."""

import dataclasses

from pydrake.systems.framework import OutputPort

from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.linear_sensors import LinearSensors, add_linear_sensors
from r2_drake.plant.motor_encoder import MotorEncoder
from r2_drake.plant.phase_current_sensor import PhaseCurrentSensor


@dataclasses.dataclass(frozen=True)
class DriverSensors:
    """The sensors of one group of drives (one Multi-Loop chain), in the chain's order."""

    encoder: MotorEncoder
    phases: PhaseCurrentSensor
    linear: LinearSensors  # motor velocity, link position and velocity, spring deflection


def add_driver_sensors(builder, plant, motor_current: OutputPort, prefix: str, joint_names, *,
                       actuation: ActuationConfig, config: SensorConfig,
                       series_elastic: bool) -> DriverSensors:
    """Encoder, phase-current (from the electrics' `motor_current`) and linear (link, spring,
    motor speed) sensors of `joint_names`, named `prefix/...`."""

    def add(kind, cls):
        system = builder.AddNamedSystem(
            f"{prefix}/{kind}", cls(plant, joint_names, actuation=actuation, config=config))
        builder.Connect(plant.get_state_output_port(), system.get_state_input_port())
        return system

    encoder = add("motor_encoder", MotorEncoder)
    phases = add("phase_current_sensor", PhaseCurrentSensor)
    builder.Connect(motor_current, phases.get_motor_current_input_port())
    linear = add_linear_sensors(builder, plant, prefix, joint_names, actuation=actuation,
                                config=config, series_elastic=series_elastic)
    return DriverSensors(encoder, phases, linear)
