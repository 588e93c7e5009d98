"""PhaseCurrentSensor: the bridge's current sensing on two of the three legs (paper II-A)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake import layout
from r2_drake.errors import within
from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant import kernels
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.drive_index import actuator_names, drive_index
from r2_drake.plant.sensor_noise import NoiseStream

_STREAM = 4


class PhaseCurrentSensor(LeafSystem):
    """Phase currents a and b measured, c reconstructed, from the q-axis current.

    .. pydrake_system::

        name: PhaseCurrentSensor
        input_ports:
        - motor_current
        - state
        output_ports:
        - phase_currents
        - phase_current_a
        - phase_current_b
        - phase_current_c

    Inputs: motor_current [A] the q-axis current of EVERY actuator of the plant in
    actuator-index order (MotorElectrics' output); state the plant's full state [q, v].
    Output phase_currents (`layout.phase_currents`, n = len(joint_names) in that order) =
    [phase_current_a, phase_current_b] [A], read by the CurrentLoop; the named outputs (not
    on the 5 kHz path) are its fields and the third phase:

        theta_e = pole_pairs * N * q_motor           true electrical angle
        (i_a, i_b) = phase_currents_from_q(i_q, theta_e)    r2_drake.multiloop.phase_currents
        phase_current_a, _b = quantise(i_a, _b + noise, phase_current_resolution)
        phase_current_c = -(phase_current_a + phase_current_b)   (star point: the sum is 0)

    The windings carry no d-axis current in this model (i_d = 0). The controller recovers
    i_q from a, b with the encoder's (quantised) electrical angle.
    """

    def __init__(self, plant, joint_names, *, actuation: ActuationConfig,
                 config: SensorConfig):
        super().__init__()
        within("SensorConfig", config.check)  # a system built alone: the class names the field
        drives = drive_index(plant, joint_names, actuation, owner="PhaseCurrentSensor")
        n = drives.size
        order = actuator_names(plant)
        self._actuator = np.array([order.index(name) for name in drives.names])
        self._q_index = drives.motor_q
        self._electrical_per_joint = drives.column("pole_pairs") * drives.column("gear_ratio")
        self._resolution = config.phase_current_resolution
        self._motor_current_port = self.DeclareVectorInputPort("motor_current", len(order))
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._layout = layout.phase_currents(n)
        self._noise = NoiseStream(self, np.full(self._layout.size, config.phase_current_noise),
                                  seed=config.seed, stream=_STREAM, period=config.period)
        tickets = {self._state_port.ticket(), self._motor_current_port.ticket(),
                   self.xd_ticket()}
        self._phase_currents_port = self.DeclareVectorOutputPort(
            "phase_currents", self._layout.size, self._calc_phases, tickets)
        ports = layout.declare_field_outputs(
            self, self._phase_currents_port, self._layout,
            ("phase_current_a", "phase_current_b"), tickets)
        self._phase_current_a_port = ports["phase_current_a"]
        self._phase_current_b_port = ports["phase_current_b"]
        self._phase_current_c_port = self.DeclareVectorOutputPort(
            "phase_current_c", n, lambda c, out: out.SetFromVector(
                -sum(np.split(self._phase_currents_port.Eval(c),
                              len(layout.PHASE_CURRENTS)))), tickets)

    def _calc_phases(self, context, out):
        kernels.phase_currents(self._electrical_per_joint, self._state_port.Eval(context),
                               self._q_index, self._motor_current_port.Eval(context),
                               self._actuator, self._noise.sample(context), self._resolution,
                               out.get_mutable_value())

    def get_phase_currents_output_port(self):
        return self._phase_currents_port

    def get_motor_current_input_port(self):
        return self._motor_current_port

    def get_state_input_port(self):
        return self._state_port

    def get_phase_current_a_output_port(self):
        return self._phase_current_a_port

    def get_phase_current_b_output_port(self):
        return self._phase_current_b_port

    def get_phase_current_c_output_port(self):
        return self._phase_current_c_port
