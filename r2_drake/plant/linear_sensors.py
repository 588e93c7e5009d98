"""The drivers' sensor signals that are linear in the plant state, as one C++ `MatrixGain`
per chain (no Python at 5 kHz), with their noise and quantisation added in Python only
where the config asks for any.

Per chain of n drives, in `layout.sensed` order (what the loops read):

    motor_velocity    [rad/s, motor side] = N qdot_motor        (+ noise: the encoder's
                      speed estimate, modelled as truth plus white noise)
    position          [rad]   = q_motor + q_spring               (absolute link encoder)
    velocity          [rad/s] = qdot_motor + qdot_spring
    spring_deflection [rad]   = -q_spring = motor coordinate - link angle (series-elastic
                      chains only; positive when the motor leads, the Multi-Loop's sign)

For a rigid joint the spring terms are absent. `SensedNoise` adds each sensor's seeded
noise stream and quantises (`SensorConfig`). Readable signals for users and logs
(position_measured, velocity_measured, torque_measured = k_spring * spring_deflection, with
k_spring the calibrated spring of the actuation config) are further C++ gains of the sensed
vector, not evaluated at 5 kHz unless something reads them. The plant's spring also has
structural damping, which torque_measured does not see.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import OutputPort
from pydrake.systems.primitives import MatrixGain

from r2_drake import layout
from r2_drake.errors import within
from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.drive_index import drive_index
from r2_drake.plant.sensed_noise import SensedNoise


@dataclasses.dataclass(frozen=True)
class LinearSensors:
    sensed: OutputPort  # `layout.sensed`, what the loops read
    noise: SensedNoise | None  # None when the config asks for no noise and no quantisation
    position_measured: OutputPort  # [rad] link angles
    velocity_measured: OutputPort  # [rad/s] link velocities
    torque_measured: OutputPort | None  # [N m] k_spring * spring_deflection (series elastic)


def linear_sensor_matrix(plant, joint_names, actuation: ActuationConfig, *,
                         series_elastic: bool) -> np.ndarray:
    """M with sensed = M x, x the plant's full state [q, v]."""
    drives = drive_index(plant, joint_names, actuation, owner="linear_sensors",
                         require_spring=series_elastic)
    n = drives.size
    fields = layout.sensed(n, series_elastic)
    M = np.zeros((fields.size, plant.num_multibody_states()))
    rows = np.arange(n)
    M[fields.slice("motor_velocity").start + rows, drives.motor_v] = drives.column("gear_ratio")
    for name, motor, spring in (("position", drives.motor_q, drives.spring_q),
                                ("velocity", drives.motor_v, drives.spring_v)):
        start = fields.slice(name).start
        M[start + rows, motor] = 1.0
        elastic = spring >= 0
        M[start + rows[elastic], spring[elastic]] = 1.0
    if series_elastic:
        M[fields.slice("spring_deflection").start + rows, drives.spring_q] = -1.0
    return M


def add_linear_sensors(builder, plant, prefix: str, joint_names, *,
                       actuation: ActuationConfig, config: SensorConfig,
                       series_elastic: bool) -> LinearSensors:
    within("SensorConfig", config.check)  # a system built alone: the class names the field
    n = len(joint_names)
    fields = layout.sensed(n, series_elastic)
    truth = builder.AddNamedSystem(f"{prefix}/linear_sensors", MatrixGain(linear_sensor_matrix(
        plant, joint_names, actuation, series_elastic=series_elastic)))
    builder.Connect(plant.get_state_output_port(), truth.get_input_port())
    sensed, noise = truth.get_output_port(), None
    if SensedNoise.needed(config, series_elastic):
        noise = builder.AddNamedSystem(f"{prefix}/sensed_noise",
                                       SensedNoise(n, config, series_elastic=series_elastic))
        builder.Connect(sensed, noise.get_sensed_truth_input_port())
        sensed = noise.get_sensed_output_port()

    def pick(name, field, gain):
        system = builder.AddNamedSystem(
            f"{prefix}/{name}", MatrixGain(np.reshape(gain, (-1, 1)) * fields.selector(field)))
        builder.Connect(sensed, system.get_input_port())
        return system.get_output_port()

    torque = None
    if series_elastic:
        stiffness = drive_index(plant, joint_names, actuation, owner="linear_sensors",
                                require_spring=True).column("spring_stiffness")
        torque = pick("torque_measured", "spring_deflection", stiffness)
    return LinearSensors(sensed, noise, pick("position_measured", "position", 1.0),
                         pick("velocity_measured", "velocity", 1.0), torque)
