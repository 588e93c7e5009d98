"""CurrentLoop: the innermost Multi-Loop loop, q-axis current to bridge voltage (paper II-A)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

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

    Equations (T = period; R, L, k_e the controller's belief (`ActuatorModel`); a = exp(-R T
    / L): the bridge holds the voltage over one period, so the believed winding is exactly
    i[k+1] = a i[k] + (1 - a)(v - k_e omega) / R, as in `r2_drake/plant/motor_electrics.py`):

        i_cmd = clip(current_desired, +-current_limit)                current limiting
        i_hat = the measured i_q (Clarke/Park of the phases), or for sensorless joints the
                model's prediction p (below)
        v_ff  = R (i_cmd - a i_hat) / (1 - a) + k_e omega     deadbeat: i[k+1] = i_cmd
        e     = i_cmd - i_hat        (0 for sensorless joints: feedforward only)
        v     = clip(v_ff + kp e + ki I, +-bus_voltage)
        I    += T e                  at each tick, except while v is saturated and e pushes it
                                     further (anti-windup)
        p    <- a i_hat + (1 - a)(v - k_e omega) / R       the model's current at the next tick

    The feedforward is the held voltage that takes the believed winding from i_hat to i_cmd
    in one tick, so a step does not overshoot when the belief is right; its a R / (1 - a) on
    i_hat already is a deadbeat proportional feedback, which kp only adds to (the gains file
    uses kp = 0). The integral removes what the model misses (a wrong R or L): it is stepped
    with e as the update sees it, and with the plant stepping first at the tick
    (MotorElectrics and a discrete MultibodyPlant use unrestricted updates) that is
    i_cmd[k] - i[k+1], the error the held voltage left, zero on a step with a right belief.
    With the feedforward off (electrical_feedforward false) the loop is a plain PI.
    Sensorless joints ("can also be used without direct current sensing") run the same model
    on their own prediction p, which includes the bus-voltage clipping. The phase inputs are not
    evaluated when every joint is sensorless (nor declared as prerequisites: no feedthrough
    from them); current_limited depends on current_desired only.

    Firmware order: `voltage` is a direct-feedthrough function of this tick's inputs and the
    state (I, p) left by the previous tick, so the whole Multi-Loop chain is one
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
        self._all_sensed = bool(self._sensed.all())
        feedforward = stack(configs, "electrical_feedforward")
        resistance = actuators.resistance
        self._decay = np.exp(-resistance * self._period / actuators.inductance)  # a
        self._gain = (1.0 - self._decay) / resistance  # (1 - a) / R [A/V]
        self._gain_ff = feedforward / self._gain  # R / (1 - a), 0 without feedforward
        self._ke = actuators.back_emf_constant
        self._ke_ff = feedforward * self._ke
        self._current_limit = actuators.current_limit
        self._minus_current_limit = -actuators.current_limit
        self._bus_voltage = actuators.bus_voltage
        self._minus_bus_voltage = -actuators.bus_voltage

        self._current_desired_port = self.DeclareVectorInputPort("current_desired", n)
        self._phase_current_a_port = self.DeclareVectorInputPort("phase_current_a", n)
        self._phase_current_b_port = self.DeclareVectorInputPort("phase_current_b", n)
        self._electrical_angle_port = self.DeclareVectorInputPort("electrical_angle", n)
        self._motor_velocity_port = self.DeclareVectorInputPort("motor_velocity", n)
        # Each only where it is read: I with sensing, p without.
        if self._any_sensed:
            self._integral_index = self.DeclareDiscreteState(n)  # integral of e [A s]
        if not self._all_sensed:
            self._predicted_index = self.DeclareDiscreteState(n)  # p, the model's i_q [A]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        # The law once per tick, shared by the outputs and the update.
        inputs = [self._current_desired_port, self._motor_velocity_port]
        if self._any_sensed:
            inputs += [self._phase_current_a_port, self._phase_current_b_port,
                       self._electrical_angle_port]
        self._law = self.DeclareCacheEntry(
            "law", ValueProducer(allocate=AbstractValue.Make(()).Clone, calc=self._calc_law),
            {self.xd_ticket()} | {port.ticket() for port in inputs})
        law = {self._law.ticket()}
        self._voltage_port = self.DeclareVectorOutputPort(
            "voltage", n, lambda c, out: out.SetFromVector(self._law.Eval(c)[0]), law)
        self._voltage_saturated_port = self.DeclareVectorOutputPort(
            "voltage_saturated", n,
            lambda c, out: out.SetFromVector(self._law.Eval(c)[1].astype(float)), law)
        self._current_limited_port = self.DeclareVectorOutputPort(
            "current_limited", n, self._calc_current_limited,
            {self._current_desired_port.ticket()})

    @property
    def period(self) -> float:
        return self._period

    def _calc_law(self, context, value):
        """(voltage, saturated, error, next prediction p or None) at this tick."""
        i_cmd = self._current_desired_port.Eval(context).clip(
            self._minus_current_limit, self._current_limit)
        xd = context.get_discrete_state()
        omega = self._motor_velocity_port.Eval(context)
        i_hat = None if self._all_sensed else xd.value(self._predicted_index)
        error, feedback = None, 0.0  # sensorless only: no feedback, no I
        if self._any_sensed:
            measured = q_current_from_phases(self._phase_current_a_port.Eval(context),
                                             self._phase_current_b_port.Eval(context),
                                             self._electrical_angle_port.Eval(context))
            error = i_cmd - measured
            if not self._all_sensed:
                error = np.where(self._sensed, error, 0.0)
                measured = np.where(self._sensed, measured, i_hat)
            i_hat = measured
            feedback = self._kp * error + self._ki * xd.value(self._integral_index)
        v = self._gain_ff * (i_cmd - self._decay * i_hat) + self._ke_ff * omega + feedback
        saturated = np.abs(v) > self._bus_voltage
        v = v.clip(self._minus_bus_voltage, self._bus_voltage)
        predicted = None if self._all_sensed else (
            self._decay * i_hat + self._gain * (v - self._ke * omega))
        value.set_value((v, saturated, error, predicted))

    def _calc_current_limited(self, context, out):
        desired = self._current_desired_port.Eval(context)
        out.SetFromVector((np.abs(desired) > self._current_limit).astype(float))

    def _update(self, context, discrete_state):
        # discrete_state starts as a copy of the context's: write only what changes.
        v, saturated, error, predicted = self._law.Eval(context)
        if self._any_sensed:
            step = self._period * error
            winding = saturated & (error * v > 0.0)
            if winding.any():
                step = np.where(winding, 0.0, step)
            discrete_state.set_value(self._integral_index,
                                     discrete_state.value(self._integral_index) + step)
        if predicted is not None:
            discrete_state.set_value(self._predicted_index, predicted)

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
