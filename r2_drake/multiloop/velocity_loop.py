"""VelocityLoop: motor velocity to desired q-axis current, with the virtual hardstop."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.multiloop.config import (
    ActuatorModel,
    VelocityLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
)


class VelocityLoop(LeafSystem):
    """Tracks the desired motor velocity of N joints from the motor encoders (paper II-A).

    .. pydrake_system::

        name: VelocityLoop
        input_ports:
        - motor_velocity_desired
        - motor_acceleration_desired
        - motor_position
        - motor_velocity
        output_ports:
        - current_desired
        - velocity_limited
        - hardstop_active

    Ports (size N): motor_velocity_desired [rad/s], motor_acceleration_desired [rad/s^2],
    motor_position [rad], motor_velocity [rad/s], all MOTOR side (= gear_ratio * the joint-side
    motor coordinate; motor_position is zero at the joint's zero). Outputs: current_desired
    [A] q-axis, to the CurrentLoop; velocity_limited and hardstop_active: 1.0 where the speed
    limit or the virtual hardstop changed this tick's command, else 0.0.

    Equations (N = gear ratio, q_m = motor_position / N, T = period):

        w_cmd = clip(w_des, +-N velocity_limit)                          motor speed limit
        w_up  =  N sqrt(2 a_hs max(q_upper - margin - q_m, 0))           virtual hardstop:
        w_lo  = -N sqrt(2 a_hs max(q_m - q_lower - margin, 0))           braking at a_hs
        w_ref = clip(w_cmd, w_lo, w_up)                                  stops inside limits
        e     = w_ref - w
        tau_m = kp e + ki I + F_c tanh(w_ref / w_s) + b w_ref + J alpha  friction, inertia ff
        i_des = tau_m / k_t
        I    += T e          at each tick, except while |i_des| > current_limit and e pushes
                             it further (anti-windup)

    alpha is motor_acceleration_desired, zeroed where the command was limited (it no longer
    describes w_ref). F_c, b, J, k_t are the controller's belief (`ActuatorModel`). The output
    is direct feedthrough (see `r2_drake/multiloop/__init__.py` for the one-tick chain).
    """

    def __init__(self, configs: list[VelocityLoopConfig], actuators: ActuatorModel):
        super().__init__()
        n = check_size(actuators, configs, "VelocityLoop")
        self._period = common_period(configs, "VelocityLoop")
        self._kp = nonnegative(configs, "kp", "VelocityLoop")
        self._ki = nonnegative(configs, "ki", "VelocityLoop")
        smoothing = stack(configs, "coulomb_smoothing_velocity")
        deceleration = stack(configs, "hardstop_deceleration")
        margin = nonnegative(configs, "hardstop_margin", "VelocityLoop")
        for name, value in (("coulomb_smoothing_velocity", smoothing),
                            ("hardstop_deceleration", deceleration)):
            if not np.all(value > 0):
                raise ValueError(f"VelocityLoop: {name} = {value}; must be > 0")
        if not np.all(actuators.position_upper - actuators.position_lower > 2 * margin):
            raise ValueError(f"VelocityLoop: hardstop_margin = {margin} leaves no travel "
                             "between position_lower and position_upper")
        friction = stack(configs, "friction_feedforward")
        self._coulomb = friction * actuators.coulomb_friction
        self._viscous = friction * actuators.viscous_friction
        self._inv_smoothing = 1.0 / smoothing
        self._inertia = stack(configs, "inertia_feedforward") * actuators.rotor_inertia
        self._gear = actuators.gear_ratio
        self._minus_gear = -actuators.gear_ratio
        self._speed_limit = actuators.gear_ratio * actuators.velocity_limit
        self._minus_speed_limit = -self._speed_limit
        self._brake = 2.0 * deceleration  # 2 a_hs [rad/s^2, joint]
        self._upper = actuators.position_upper - margin
        self._lower = actuators.position_lower + margin
        self._inv_kt = 1.0 / actuators.torque_constant
        self._current_limit = actuators.current_limit

        self._motor_velocity_desired_port = self.DeclareVectorInputPort(
            "motor_velocity_desired", n)
        self._motor_acceleration_desired_port = self.DeclareVectorInputPort(
            "motor_acceleration_desired", n)
        self._motor_position_port = self.DeclareVectorInputPort("motor_position", n)
        self._motor_velocity_port = self.DeclareVectorInputPort("motor_velocity", n)
        self._integral_index = self.DeclareDiscreteState(n)  # integral of e [rad, motor]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        # The law once per tick, shared by the outputs and the update.
        self._law = self.DeclareCacheEntry(
            "law", ValueProducer(allocate=AbstractValue.Make(()).Clone, calc=self._calc_law),
            {self.xd_ticket()}
            | {self.get_input_port(i).ticket() for i in range(self.num_input_ports())})
        law = {self._law.ticket()}
        self._current_desired_port = self.DeclareVectorOutputPort(
            "current_desired", n, lambda c, out: out.SetFromVector(self._law.Eval(c)[0]), law)
        self._velocity_limited_port = self.DeclareVectorOutputPort(
            "velocity_limited", n, self._calc_velocity_limited, law)
        self._hardstop_active_port = self.DeclareVectorOutputPort(
            "hardstop_active", n, self._calc_hardstop_active, law)

    @property
    def period(self) -> float:
        return self._period

    def _calc_law(self, context, value):
        """(current, error, w_cmd, w_ref) at this tick."""
        desired = self._motor_velocity_desired_port.Eval(context)
        w_cmd = desired.clip(self._minus_speed_limit, self._speed_limit)
        q_m = self._motor_position_port.Eval(context) / self._gear
        w_up = self._gear * np.sqrt(self._brake * np.maximum(self._upper - q_m, 0.0))
        w_lo = self._minus_gear * np.sqrt(self._brake * np.maximum(q_m - self._lower, 0.0))
        w_ref = w_cmd.clip(w_lo, w_up)
        alpha = self._motor_acceleration_desired_port.Eval(context)
        limited = w_ref != desired  # = velocity_limited | hardstop_active
        if limited.any():
            alpha = np.where(limited, 0.0, alpha)
        error = w_ref - self._motor_velocity_port.Eval(context)
        torque = (self._kp * error
                  + self._ki * context.get_discrete_state().value(self._integral_index)
                  + self._coulomb * np.tanh(w_ref * self._inv_smoothing)
                  + self._viscous * w_ref + self._inertia * alpha)
        value.set_value((torque * self._inv_kt, error, w_cmd, w_ref))

    def _calc_velocity_limited(self, context, out):
        w_cmd = self._law.Eval(context)[2]
        out.SetFromVector((w_cmd != self._motor_velocity_desired_port.Eval(context)).astype(float))

    def _calc_hardstop_active(self, context, out):
        _, _, w_cmd, w_ref = self._law.Eval(context)
        out.SetFromVector((w_ref != w_cmd).astype(float))

    def _update(self, context, discrete_state):
        current, error, _, _ = self._law.Eval(context)
        step = self._period * error
        winding = (np.abs(current) > self._current_limit) & (error * current > 0.0)
        if winding.any():
            step = np.where(winding, 0.0, step)
        discrete_state.set_value(self._integral_index,
                                 discrete_state.value(self._integral_index) + step)

    def get_motor_velocity_desired_input_port(self):
        return self._motor_velocity_desired_port

    def get_motor_acceleration_desired_input_port(self):
        return self._motor_acceleration_desired_port

    def get_motor_position_input_port(self):
        return self._motor_position_port

    def get_motor_velocity_input_port(self):
        return self._motor_velocity_port

    def get_current_desired_output_port(self):
        return self._current_desired_port

    def get_velocity_limited_output_port(self):
        return self._velocity_limited_port

    def get_hardstop_active_output_port(self):
        return self._hardstop_active_port
