"""LinkPositionSensor: the joint's output (link) angle and velocity."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.drive_index import drive_index
from r2_drake.plant.sensor_noise import NoiseStream, quantise

_STREAM = 2


class LinkPositionSensor(LeafSystem):
    """Link angle = motor coordinate + spring deflection, as an absolute link encoder reads it.

    .. pydrake_system::

        name: LinkPositionSensor
        input_ports:
        - state
        output_ports:
        - position_measured
        - velocity_measured

    Input: the plant's full state [q, v]. Outputs (n = len(joint_names), joint side):
    position_measured [rad] = quantise(q_motor + q_spring + noise, link_position_resolution);
    velocity_measured [rad/s] = qdot_motor + qdot_spring + noise. For a rigid joint the
    spring terms are 0. These feed the ImpedanceLoop (and the TorqueLoop's velocity).
    """

    def __init__(self, plant, joint_names, *, actuation: ActuationConfig,
                 config: SensorConfig):
        super().__init__()
        config.check()
        self._drives = drive_index(plant, joint_names, actuation, owner="LinkPositionSensor")
        n = self._drives.size
        self._resolution = config.link_position_resolution
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        std = np.concatenate((np.full(n, config.link_position_noise),
                              np.full(n, config.link_velocity_noise)))
        self._noise = NoiseStream(self, std, seed=config.seed, stream=_STREAM,
                                  period=config.period)
        tickets = {self._state_port.ticket(), self.xd_ticket()}
        self._position_measured_port = self.DeclareVectorOutputPort(
            "position_measured", n, lambda c, out: out.SetFromVector(quantise(
                self._drives.link_position(self._state_port.Eval(c))
                + self._noise.sample(c)[:n], self._resolution)), tickets)
        self._velocity_measured_port = self.DeclareVectorOutputPort(
            "velocity_measured", n, lambda c, out: out.SetFromVector(
                self._drives.link_velocity(self._state_port.Eval(c))
                + self._noise.sample(c)[n:]), tickets)

    def get_state_input_port(self):
        return self._state_port

    def get_position_measured_output_port(self):
        return self._position_measured_port

    def get_velocity_measured_output_port(self):
        return self._velocity_measured_port
