"""SpringDeflectionSensor: joint torque from the series spring's deflection (paper II-A)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.drive_index import drive_index
from r2_drake.plant.sensor_noise import NoiseStream, quantise

_STREAM = 3


class SpringDeflectionSensor(LeafSystem):
    """Deflection of each series-elastic joint's spring, and the joint torque it implies.

    .. pydrake_system::

        name: SpringDeflectionSensor
        input_ports:
        - state
        output_ports:
        - spring_deflection
        - torque_measured

    Input: the plant's full state [q, v]. Outputs (n = len(joint_names), series-elastic
    joints only): spring_deflection [rad] = quantise(-q_spring + noise,
    deflection_resolution) = motor coordinate - link angle (positive when the motor leads:
    the Multi-Loop's sign, `r2_drake/multiloop/__init__.py`; the model's `NAME/spring`
    coordinate is link - motor); torque_measured [N m] = k_spring * spring_deflection, the
    torque the actuator applies to the link (k_spring from the actuation config: the
    calibrated spring). The plant's spring also has structural damping, which this torque
    does not see.
    """

    def __init__(self, plant, joint_names, *, actuation: ActuationConfig,
                 config: SensorConfig):
        super().__init__()
        config.check()
        drives = drive_index(plant, joint_names, actuation, owner="SpringDeflectionSensor",
                             require_spring=True)
        n = drives.size
        self._index = drives.spring_q
        self._stiffness = drives.column("spring_stiffness")
        self._resolution = config.deflection_resolution
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._noise = NoiseStream(self, np.full(n, config.deflection_noise), seed=config.seed,
                                  stream=_STREAM, period=config.period)
        tickets = {self._state_port.ticket(), self.xd_ticket()}
        self._spring_deflection_port = self.DeclareVectorOutputPort(
            "spring_deflection", n, lambda c, out: out.SetFromVector(self._deflection(c)),
            tickets)
        self._torque_measured_port = self.DeclareVectorOutputPort(
            "torque_measured", n, lambda c, out: out.SetFromVector(
                self._stiffness * self._deflection(c)), tickets)

    def _deflection(self, context):
        raw = -self._state_port.Eval(context)[self._index] + self._noise.sample(context)
        return quantise(raw, self._resolution)

    def get_state_input_port(self):
        return self._state_port

    def get_spring_deflection_output_port(self):
        return self._spring_deflection_port

    def get_torque_measured_output_port(self):
        return self._torque_measured_port
