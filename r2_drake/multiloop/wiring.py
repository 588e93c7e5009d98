"""Adding a Multi-Loop chain to a DiagramBuilder with its internal connections made.

`add_series_elastic_loops` wires impedance -> torque -> velocity -> current; `add_rigid_loops`
wires position -> velocity -> current. The caller connects the sensor inputs, RoboDyn's inputs
and the voltage (the table in each returned dataclass' docstring). With `latch=True` a
ZeroOrderHold at the CurrentLoop's period holds the voltage (for continuous or faster-stepping
plants); leave it False when the plant is discrete at that period (its step is the latch).
"""

import dataclasses
from collections.abc import Sequence

from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import ZeroOrderHold

from r2_drake.multiloop.config import ActuatorModel, RigidJointGains, SeriesElasticGains
from r2_drake.multiloop.current_loop import CurrentLoop
from r2_drake.multiloop.impedance_loop import ImpedanceLoop
from r2_drake.multiloop.position_loop import PositionLoop
from r2_drake.multiloop.torque_loop import TorqueLoop
from r2_drake.multiloop.velocity_loop import VelocityLoop


@dataclasses.dataclass(frozen=True)
class SeriesElasticLoops:
    """Left for the caller to connect:
    impedance: position_measured, velocity_measured (link), desired_state, stiffness, damping,
      torque_limit, torque_feedforward, gravity_torque;
    torque: spring_deflection, velocity_measured (link);
    velocity: motor_position, motor_velocity;
    current: phase_current_a, phase_current_b, electrical_angle, motor_velocity;
    `voltage` to the plant.
    """

    impedance: ImpedanceLoop
    torque: TorqueLoop
    velocity: VelocityLoop
    current: CurrentLoop
    latch: LeafSystem | None
    voltage: OutputPort  # the latched voltage when latch, else the CurrentLoop's


@dataclasses.dataclass(frozen=True)
class RigidLoops:
    """Left for the caller to connect:
    position: position_measured, desired_state; velocity: motor_position, motor_velocity;
    current: phase_current_a, phase_current_b (unless sensorless), electrical_angle,
    motor_velocity; `voltage` to the plant.
    """

    position: PositionLoop
    velocity: VelocityLoop
    current: CurrentLoop
    latch: LeafSystem | None
    voltage: OutputPort


def _add_inner(builder, prefix, gains, actuators, latch):
    velocity = builder.AddNamedSystem(
        f"{prefix}/velocity_loop", VelocityLoop([g.velocity for g in gains], actuators))
    current = builder.AddNamedSystem(
        f"{prefix}/current_loop", CurrentLoop([g.current for g in gains], actuators))
    builder.Connect(velocity.get_current_desired_output_port(),
                    current.get_current_desired_input_port())
    hold = None
    voltage = current.get_voltage_output_port()
    if latch:
        hold = builder.AddNamedSystem(f"{prefix}/voltage_hold",
                                      ZeroOrderHold(current.period, actuators.size))
        builder.Connect(voltage, hold.get_input_port())
        voltage = hold.get_output_port()
    return velocity, current, hold, voltage


def _connect_velocity_command(builder, source, velocity):
    builder.Connect(source.get_motor_velocity_desired_output_port(),
                    velocity.get_motor_velocity_desired_input_port())
    builder.Connect(source.get_motor_acceleration_desired_output_port(),
                    velocity.get_motor_acceleration_desired_input_port())


def add_series_elastic_loops(builder: DiagramBuilder, gains: Sequence[SeriesElasticGains],
                             actuators: ActuatorModel, *, prefix: str = "multiloop",
                             latch: bool = False) -> SeriesElasticLoops:
    """Impedance -> torque -> velocity -> current for the joints of `gains` (one per joint)."""
    impedance = builder.AddNamedSystem(
        f"{prefix}/impedance_loop", ImpedanceLoop([g.impedance for g in gains]))
    torque = builder.AddNamedSystem(
        f"{prefix}/torque_loop", TorqueLoop([g.torque for g in gains], actuators))
    velocity, current, hold, voltage = _add_inner(builder, prefix, gains, actuators, latch)
    builder.Connect(impedance.get_torque_desired_output_port(),
                    torque.get_torque_desired_input_port())
    builder.Connect(impedance.get_acceleration_desired_output_port(),
                    torque.get_acceleration_desired_input_port())
    _connect_velocity_command(builder, torque, velocity)
    return SeriesElasticLoops(impedance, torque, velocity, current, hold, voltage)


def add_rigid_loops(builder: DiagramBuilder, gains: Sequence[RigidJointGains],
                    actuators: ActuatorModel, *, prefix: str = "multiloop_rigid",
                    latch: bool = False) -> RigidLoops:
    """Position -> velocity -> current for the joints of `gains` (one rate per call)."""
    position = builder.AddNamedSystem(
        f"{prefix}/position_loop", PositionLoop([g.position for g in gains], actuators))
    velocity, current, hold, voltage = _add_inner(builder, prefix, gains, actuators, latch)
    _connect_velocity_command(builder, position, velocity)
    return RigidLoops(position, velocity, current, hold, voltage)
