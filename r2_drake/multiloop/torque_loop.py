"""TorqueLoop: joint torque from spring deflection to a motor velocity command (paper II-A)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.multiloop.config import (
    ActuatorModel,
    TorqueLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
)


class TorqueLoop(LeafSystem):
    """Tracks the desired joint torque of N series-elastic joints.

    .. pydrake_system::

        name: TorqueLoop
        input_ports:
        - torque_desired
        - acceleration_desired
        - spring_deflection
        - velocity_measured
        output_ports:
        - motor_velocity_desired
        - motor_acceleration_desired
        - torque_measured

    Ports (size N): torque_desired [N m, joint], acceleration_desired [rad/s^2, joint] (the
    ImpedanceLoop's reference acceleration), spring_deflection [rad] = motor angle / N - link
    angle (positive when the motor leads, so k_s * deflection is the torque the actuator
    applies to the link; it is MINUS the position of the model's `NAME/spring` joint, whose
    coordinate is link - motor), velocity_measured [rad/s] LINK velocity. Outputs:
    motor_velocity_desired
    [rad/s] and motor_acceleration_desired [rad/s^2], MOTOR side, to the VelocityLoop;
    torque_measured [N m] = k_s * deflection (k_s: the controller's spring belief).

    A series spring turns motor velocity into torque rate, d tau/dt = k_s (w_m / N - qdot), so

        e       = tau_des - k_s delta
        w_des   = N [ qdot + (d tau_des/dt) / k_s + (kp e + ki I) / k_s ]    rate feedforward
        alpha   = N a_des                                         acceleration feedforward
        I      += T e                                             at each tick

    d tau_des/dt = (tau_des - tau_des[k-1]) / T (the previous command starts at 0, as the
    ImpedanceLoop's filtered output does). With the inner loop ideal the torque error obeys
    de/dt = -kp e - ki I: kp [1/s] is the torque bandwidth. The motor acceleration
    feedforward lets the VelocityLoop supply the rotor's inertial torque while the link
    accelerates instead of waiting for a velocity error. Direct feedthrough (see
    `r2_drake/multiloop/__init__.py`): motor_velocity_desired from torque_desired,
    spring_deflection and velocity_measured; motor_acceleration_desired from
    acceleration_desired only and torque_measured from spring_deflection only.
    """

    def __init__(self, configs: list[TorqueLoopConfig], actuators: ActuatorModel):
        super().__init__()
        n = check_size(actuators, configs, "TorqueLoop")
        self._period = common_period(configs, "TorqueLoop")
        if not np.all(actuators.spring_stiffness > 0):
            raise ValueError(f"TorqueLoop: spring_stiffness = {actuators.spring_stiffness}; "
                             "every joint of a TorqueLoop must be series-elastic (> 0)")
        self._stiffness = actuators.spring_stiffness
        inv_k = 1.0 / actuators.spring_stiffness
        self._gear = actuators.gear_ratio
        self._kp_over_k = nonnegative(configs, "kp", "TorqueLoop") * inv_k
        self._ki_over_k = nonnegative(configs, "ki", "TorqueLoop") * inv_k
        self._rate_ff = stack(configs, "rate_feedforward")
        self._torque_rate_gain = self._rate_ff * inv_k / self._period
        self._accel_ff = stack(configs, "acceleration_feedforward") * actuators.gear_ratio

        self._torque_desired_port = self.DeclareVectorInputPort("torque_desired", n)
        self._acceleration_desired_port = self.DeclareVectorInputPort("acceleration_desired", n)
        self._spring_deflection_port = self.DeclareVectorInputPort("spring_deflection", n)
        self._velocity_measured_port = self.DeclareVectorInputPort("velocity_measured", n)
        self._integral_index = self.DeclareDiscreteState(n)  # integral of e [N m s]
        self._previous_index = self.DeclareDiscreteState(n)  # tau_des at the last tick [N m]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        # The law once per tick, shared by the velocity output and the update.
        self._law = self.DeclareCacheEntry(
            "law", ValueProducer(allocate=AbstractValue.Make(()).Clone, calc=self._calc_law),
            {self.xd_ticket(), self._torque_desired_port.ticket(),
             self._spring_deflection_port.ticket(), self._velocity_measured_port.ticket()})
        self._motor_velocity_desired_port = self.DeclareVectorOutputPort(
            "motor_velocity_desired", n, lambda c, out: out.SetFromVector(self._law.Eval(c)[0]),
            {self._law.ticket()})
        self._motor_acceleration_desired_port = self.DeclareVectorOutputPort(
            "motor_acceleration_desired", n, lambda c, out: out.SetFromVector(
                self._accel_ff * self._acceleration_desired_port.Eval(c)),
            {self._acceleration_desired_port.ticket()})
        self._torque_measured_port = self.DeclareVectorOutputPort(
            "torque_measured", n, lambda c, out: out.SetFromVector(
                self._stiffness * self._spring_deflection_port.Eval(c)),
            {self._spring_deflection_port.ticket()})

    @property
    def period(self) -> float:
        return self._period

    def _calc_law(self, context, value):
        """(motor velocity command, error, desired torque) at this tick."""
        tau_des = self._torque_desired_port.Eval(context)
        error = tau_des - self._stiffness * self._spring_deflection_port.Eval(context)
        xd = context.get_discrete_state()
        link_rate = (self._rate_ff * self._velocity_measured_port.Eval(context)
                     + self._torque_rate_gain * (tau_des - xd.value(self._previous_index)))
        w_des = self._gear * (link_rate + self._kp_over_k * error
                              + self._ki_over_k * xd.value(self._integral_index))
        value.set_value((w_des, error, tau_des))

    def _update(self, context, discrete_state):
        _, error, tau_des = self._law.Eval(context)
        discrete_state.set_value(self._integral_index,
                                 discrete_state.value(self._integral_index)
                                 + self._period * error)
        discrete_state.set_value(self._previous_index, tau_des)

    def get_torque_desired_input_port(self):
        return self._torque_desired_port

    def get_acceleration_desired_input_port(self):
        return self._acceleration_desired_port

    def get_spring_deflection_input_port(self):
        return self._spring_deflection_port

    def get_velocity_measured_input_port(self):
        return self._velocity_measured_port

    def get_motor_velocity_desired_output_port(self):
        return self._motor_velocity_desired_port

    def get_motor_acceleration_desired_output_port(self):
        return self._motor_acceleration_desired_port

    def get_torque_measured_output_port(self):
        return self._torque_measured_port
