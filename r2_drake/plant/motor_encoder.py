"""MotorEncoder: the motor-mounted incremental encoder of each drive (paper II-A)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake import layout
from r2_drake.errors import within
from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant import kernels
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.drive_index import drive_index


class MotorEncoder(LeafSystem):
    """Motor angle in encoder counts, and the electrical angle the driver commutates with.

    .. pydrake_system::

        name: MotorEncoder
        input_ports:
        - state
        output_ports:
        - encoder
        - counts
        - motor_position
        - electrical_angle

    Input: the plant's full state [q, v]. Output encoder (`layout.encoder`, n =
    len(joint_names) in that order) = [motor_position, electrical_angle, counts], read by the
    loops; its fields are also named outputs (not on the 5 kHz path):
    counts [counts] = floor(theta_m c / 2 pi), theta_m = N q_motor the motor angle, c the
    group's encoder_counts_per_rev (zero at the joint's zero: a homed incremental encoder);
    motor_position [rad, motor side] = 2 pi counts / c; electrical_angle [rad] = pole_pairs *
    motor_position. With `encoder_quantised` false, counts and motor_position carry the exact
    angle. The driver's speed estimate (truth plus white noise rather than a count
    difference, which at 5 kHz would step in 7.7 rad/s increments) is linear in the state: it
    is the `motor_velocity` of `linear_sensors.py`.
    """

    def __init__(self, plant, joint_names, *, actuation: ActuationConfig,
                 config: SensorConfig):
        super().__init__()
        within("SensorConfig", config.check)  # a system built alone: the class names the field
        drives = drive_index(plant, joint_names, actuation, owner="MotorEncoder")
        counts_per_rev = drives.column("encoder_counts_per_rev")
        rad_per_count = 2.0 * np.pi / counts_per_rev
        self._params = layout.table(  # kernels.encoder_counts's
            layout.ENCODER_PARAMS, gear_ratio=drives.column("gear_ratio"),
            counts_per_rad=counts_per_rev / (2.0 * np.pi), rad_per_count=rad_per_count,
            electrical_per_count=drives.column("pole_pairs") * rad_per_count)
        self._q_index = drives.motor_q
        self._quantised = config.encoder_quantised
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._layout = layout.encoder(drives.size)
        tickets = {self._state_port.ticket()}
        self._encoder_port = self.DeclareVectorOutputPort(
            "encoder", self._layout.size, self._calc_encoder, tickets)
        ports = layout.declare_field_outputs(
            self, self._encoder_port, self._layout,
            ("counts", "motor_position", "electrical_angle"), tickets)
        self._counts_port = ports["counts"]
        self._motor_position_port = ports["motor_position"]
        self._electrical_angle_port = ports["electrical_angle"]

    def _calc_encoder(self, context, out):
        kernels.encoder_counts(self._params, self._state_port.Eval(context), self._q_index,
                               self._quantised, out.get_mutable_value())

    def get_state_input_port(self):
        return self._state_port

    def get_encoder_output_port(self):
        return self._encoder_port

    def get_counts_output_port(self):
        return self._counts_port

    def get_motor_position_output_port(self):
        return self._motor_position_port

    def get_electrical_angle_output_port(self):
        return self._electrical_angle_port
