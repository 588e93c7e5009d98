"""MotorEncoder: the motor-mounted incremental encoder of each drive (paper II-A)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.drive_index import drive_index
from r2_drake.plant.sensor_noise import NoiseStream

_STREAM = 1  # noise stream id of this sensor (each sensor has its own)


class MotorEncoder(LeafSystem):
    """Motor angle in encoder counts, the motor speed and the electrical angle.

    .. pydrake_system::

        name: MotorEncoder
        input_ports:
        - state
        output_ports:
        - counts
        - motor_position
        - motor_velocity
        - electrical_angle

    Input: the plant's full state [q, v]. Outputs (n = len(joint_names), in that order):
    counts [counts] = floor(theta_m c / 2 pi), theta_m = N q_motor the motor angle, c the
    group's encoder_counts_per_rev (zero at the joint's zero: a homed incremental encoder);
    motor_position [rad, motor side] = 2 pi counts / c; motor_velocity [rad/s, motor side]
    = N qdot_motor + noise (the driver's speed estimate, modelled as truth plus white noise
    rather than a count difference, which at 5 kHz would step in 7.7 rad/s increments);
    electrical_angle [rad] = pole_pairs * motor_position (what the driver commutates with).
    With `encoder_quantised` false, counts and motor_position carry the exact angle.
    """

    def __init__(self, plant, joint_names, *, actuation: ActuationConfig,
                 config: SensorConfig):
        super().__init__()
        config.check()
        drives = drive_index(plant, joint_names, actuation, owner="MotorEncoder")
        n = drives.size
        self._q_index, self._v_index = drives.motor_q, drives.motor_v
        self._gear = drives.column("gear_ratio")
        counts_per_rev = drives.column("encoder_counts_per_rev")
        self._counts_per_rad = counts_per_rev / (2.0 * np.pi)
        self._rad_per_count = 2.0 * np.pi / counts_per_rev
        self._quantised = config.encoder_quantised
        self._pole_pairs = drives.column("pole_pairs")
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._noise = NoiseStream(self, np.full(n, config.motor_velocity_noise),
                                  seed=config.seed, stream=_STREAM, period=config.period)
        tickets = {self._state_port.ticket(), self.xd_ticket()}
        # counts, motor_position and electrical_angle share one count per tick (cache entry).
        self._count = self.DeclareCacheEntry(
            "counts", ValueProducer(allocate=AbstractValue.Make(np.zeros(n)).Clone,
                                    calc=lambda c, v: v.set_value(self._counts(c))),
            {self._state_port.ticket()})

        def output(name, function, prerequisites):
            return self.DeclareVectorOutputPort(
                name, n, lambda c, out: out.SetFromVector(function(c)), prerequisites)

        counted = {self._count.ticket()}
        self._counts_port = output("counts", self._count.Eval, counted)
        self._motor_position_port = output(
            "motor_position", lambda c: self._count.Eval(c) * self._rad_per_count, counted)
        self._motor_velocity_port = output("motor_velocity", self._velocity, tickets)
        self._electrical_angle_port = output(
            "electrical_angle",
            lambda c: self._pole_pairs * self._rad_per_count * self._count.Eval(c), counted)

    def _counts(self, context):
        angle = self._gear * self._state_port.Eval(context)[self._q_index]
        counts = angle * self._counts_per_rad
        return np.floor(counts) if self._quantised else counts

    def _velocity(self, context):
        velocity = self._gear * self._state_port.Eval(context)[self._v_index]
        return velocity + self._noise.sample(context)

    def get_state_input_port(self):
        return self._state_port

    def get_counts_output_port(self):
        return self._counts_port

    def get_motor_position_output_port(self):
        return self._motor_position_port

    def get_motor_velocity_output_port(self):
        return self._motor_velocity_port

    def get_electrical_angle_output_port(self):
        return self._electrical_angle_port
