"""CurrentLoop: the innermost Multi-Loop loop, q-axis current to bridge voltage (paper II-A)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.multiloop.config import (
    ActuatorModel,
    CurrentLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
)
from r2_drake.multiloop.phase_currents import q_current_from_phases


class CurrentLoop(LeafSystem):
    """Tracks the desired torque-producing current of N brushless motors.

    .. pydrake_system::

        name: CurrentLoop
        input_ports:
        - current_desired
        - phase_current_a
        - phase_current_b
        - electrical_angle
        - motor_velocity
        output_ports:
        - voltage
        - voltage_saturated
        - current_limited

    Ports (all size N, one entry per joint):
      current_desired [A] q-axis; phase_current_a, phase_current_b [A] the two sensed bridge
      phases (convention: `phase_currents.py`); electrical_angle [rad] = pole_pairs * motor
      angle; motor_velocity [rad/s, motor side]. Outputs: voltage [V] the q-axis bridge
      voltage command (d-axis commanded 0); voltage_saturated and current_limited: 1.0 where
      the bus voltage or the current limit clipped this tick's value, else 0.0.

    Equations (T = period, i_hat from the phases by Clarke/Park):

        i_cmd = clip(current_desired, +-current_limit)                current limiting
        e     = i_cmd - i_hat        (0 for sensorless joints: feedforward only)
        v_ff  = R i_cmd + L (i_cmd - i_cmd[k-1]) / T + k_e omega       motor + bridge model
        v     = clip(v_ff + kp e + ki I, +-bus_voltage)
        I    += T e                  at each tick, except while v is saturated and e pushes it
                                     further (anti-windup)

    R, L, k_e are the controller's belief (`ActuatorModel`); with them right the sensorless
    mode tracks with zero steady-state error (paper: "can also be used without direct current
    sensing"). The phase inputs are not evaluated when every joint is sensorless.

    Firmware order: `voltage` is a direct-feedthrough function of this tick's inputs and the
    state (I, i_cmd[k-1]) left by the previous tick, so the whole Multi-Loop chain is one
    algebraic evaluation per tick. The voltage must be latched ONCE downstream: a discrete
    plant stepping at `period` samples it, or put a ZeroOrderHold(period) in front of a
    continuous (or faster-stepping) plant. See `r2_drake/multiloop/__init__.py`.
    """

    def __init__(self, configs: list[CurrentLoopConfig], actuators: ActuatorModel):
        super().__init__()
        n = check_size(actuators, configs, "CurrentLoop")
        self._period = common_period(configs, "CurrentLoop")
        self._kp = nonnegative(configs, "kp", "CurrentLoop")
        self._ki = nonnegative(configs, "ki", "CurrentLoop")
        self._sensed = stack(configs, "current_feedback").astype(bool)
        self._any_sensed = bool(self._sensed.any())
        feedforward = stack(configs, "electrical_feedforward")
        self._r_ff = feedforward * actuators.resistance
        self._l_ff = feedforward * actuators.inductance / self._period
        self._ke_ff = feedforward * actuators.back_emf_constant
        self._current_limit = actuators.current_limit
        self._bus_voltage = actuators.bus_voltage

        self._current_desired_port = self.DeclareVectorInputPort("current_desired", n)
        self._phase_current_a_port = self.DeclareVectorInputPort("phase_current_a", n)
        self._phase_current_b_port = self.DeclareVectorInputPort("phase_current_b", n)
        self._electrical_angle_port = self.DeclareVectorInputPort("electrical_angle", n)
        self._motor_velocity_port = self.DeclareVectorInputPort("motor_velocity", n)
        self._integral_index = self.DeclareDiscreteState(n)  # integral of e [A s]
        self._previous_index = self.DeclareDiscreteState(n)  # i_cmd at the last tick [A]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._voltage_port = self.DeclareVectorOutputPort(
            "voltage", n, lambda c, out: out.SetFromVector(self._compute(c)[0]))
        self._voltage_saturated_port = self.DeclareVectorOutputPort(
            "voltage_saturated", n, lambda c, out: out.SetFromVector(self._compute(c)[1]))
        self._current_limited_port = self.DeclareVectorOutputPort(
            "current_limited", n, lambda c, out: out.SetFromVector(self._compute(c)[2]))

    @property
    def period(self) -> float:
        return self._period

    def _compute(self, context):
        """(voltage, saturated, limited, error, i_cmd, integral) at this tick."""
        desired = self._current_desired_port.Eval(context)
        i_cmd = np.clip(desired, -self._current_limit, self._current_limit)
        limited = np.abs(desired) > self._current_limit
        if self._any_sensed:
            i_hat = q_current_from_phases(self._phase_current_a_port.Eval(context),
                                          self._phase_current_b_port.Eval(context),
                                          self._electrical_angle_port.Eval(context))
            error = np.where(self._sensed, i_cmd - i_hat, 0.0)
        else:
            error = np.zeros_like(i_cmd)
        integral = context.get_discrete_state(self._integral_index).value()
        previous = context.get_discrete_state(self._previous_index).value()
        omega = self._motor_velocity_port.Eval(context)
        v = (self._r_ff * i_cmd + self._l_ff * (i_cmd - previous) + self._ke_ff * omega
             + self._kp * error + self._ki * integral)
        saturated = np.abs(v) > self._bus_voltage
        v = np.clip(v, -self._bus_voltage, self._bus_voltage)
        return v, saturated.astype(float), limited.astype(float), error, i_cmd, integral

    def _update(self, context, discrete_state):
        v, saturated, _, error, i_cmd, integral = self._compute(context)
        winding = (saturated > 0.0) & (error * v > 0.0)
        step = np.where(winding, 0.0, self._period * error)
        discrete_state.get_mutable_vector(self._integral_index).SetFromVector(integral + step)
        discrete_state.get_mutable_vector(self._previous_index).SetFromVector(i_cmd)

    def get_current_desired_input_port(self):
        return self._current_desired_port

    def get_phase_current_a_input_port(self):
        return self._phase_current_a_port

    def get_phase_current_b_input_port(self):
        return self._phase_current_b_port

    def get_electrical_angle_input_port(self):
        return self._electrical_angle_port

    def get_motor_velocity_input_port(self):
        return self._motor_velocity_port

    def get_voltage_output_port(self):
        return self._voltage_port

    def get_voltage_saturated_output_port(self):
        return self._voltage_saturated_port

    def get_current_limited_output_port(self):
        return self._current_limited_port
