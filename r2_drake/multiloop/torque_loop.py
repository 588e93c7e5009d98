"""TorqueLoop: joint torque from spring deflection to a motor velocity command (paper II-A)."""

import numpy as np

from r2_drake import layout
from r2_drake.multiloop.bundle_loop import BundleLoop
from r2_drake.multiloop.config import (
    ActuatorModel,
    TorqueLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
)
from r2_drake.multiloop.kernels import torque as kernel


class TorqueLoop(BundleLoop):
    """Tracks the desired joint torque of N series-elastic joints.

    .. pydrake_system::

        name: TorqueLoop
        input_ports:
        - torque_command
        - sensed
        output_ports:
        - bundle
        - motor_velocity_desired
        - motor_acceleration_desired
        - torque_measured

    Ports (n joints): torque_command, the ImpedanceLoop's bundle (`layout.impedance`), of
    which torque_desired [N m, joint] and acceleration_desired [rad/s^2, joint];
    sensed (`layout.sensed`, series-elastic) of which spring_deflection [rad] = motor angle /
    N - link angle (positive when the motor leads, so k_s * deflection is the torque the
    actuator applies to the link; it is MINUS the position of the model's `NAME/spring`
    joint, whose coordinate is link - motor) and velocity [rad/s] of the LINK. Output bundle
    (`layout.torque`), read by the VelocityLoop and this loop's update; its named fields
    (not on the 5 kHz path): motor_velocity_desired [rad/s] and motor_acceleration_desired
    [rad/s^2], MOTOR side; torque_measured [N m] = k_s * deflection (k_s: the controller's
    spring belief).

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
    `r2_drake/multiloop/__init__.py`).
    """

    def __init__(self, configs: list[TorqueLoopConfig], actuators: ActuatorModel):
        super().__init__(common_period(configs, "TorqueLoop"))
        n = check_size(actuators, configs, "TorqueLoop")
        if not np.all(actuators.spring_stiffness > 0):
            raise ValueError(f"TorqueLoop: spring_stiffness = {actuators.spring_stiffness}; "
                             "every joint of a TorqueLoop must be series-elastic (> 0)")
        stiffness = actuators.spring_stiffness
        inv_k = 1.0 / stiffness
        gear = actuators.gear_ratio
        rate_ff = stack(configs, "rate_feedforward")
        self._params = layout.table(  # kernels.torque.torque_law's
            layout.TORQUE_PARAMS, stiffness=stiffness, rate_feedforward=rate_ff,
            rate_gain=rate_ff * inv_k / self._period,
            kp=nonnegative(configs, "kp", "TorqueLoop") * inv_k,
            ki=nonnegative(configs, "ki", "TorqueLoop") * inv_k, gear_ratio=gear,
            acceleration_feedforward=stack(configs, "acceleration_feedforward") * gear)
        self._stiffness = stiffness
        self._sensed = layout.sensed(n, series_elastic=True)

        self._torque_command_port = self.DeclareVectorInputPort(
            "torque_command", layout.impedance(n).size)
        self._sensed_port = self.DeclareVectorInputPort("sensed", self._sensed.size)
        # `layout.TORQUE_STATE`: integral of e (n) [N m s], tau_des at the last tick (n) [N m]
        self._state = layout.per_joint(layout.TORQUE_STATE, n)
        self.DeclareDiscreteState(self._state.size)
        self._declare_update()
        tickets = {self.xd_ticket(), self._torque_command_port.ticket(),
                   self._sensed_port.ticket()}
        ports = self._declare_bundle(layout.torque(n), tickets, (
            "motor_velocity_desired", "motor_acceleration_desired"))
        self._motor_velocity_desired_port = ports["motor_velocity_desired"]
        self._motor_acceleration_desired_port = ports["motor_acceleration_desired"]
        self._torque_measured_port = self.DeclareVectorOutputPort(
            "torque_measured", n, lambda c, out: out.SetFromVector(
                self._stiffness * self._sensed.get(self._sensed_port.Eval(c),
                                                   "spring_deflection")),
            {self._sensed_port.ticket()})

    def set_initial_torque(self, context, torque) -> None:
        """Start with `torque` [N m] as the previous command, integrator 0: a joint switched
        on holding a load, whose first command is that torque, sees no torque-rate step
        (from 0, the rate feedforward would ask for torque / (k_s T) in one tick)."""
        n = self._stiffness.size
        state = context.get_mutable_discrete_state_vector().get_mutable_value()
        state[self._state.slice("integral")] = 0.0
        state[self._state.slice("previous_command")] = layout.finite_vector(
            torque, n, "TorqueLoop initial torque", "N m")

    def _calc_bundle(self, context, out):
        kernel.torque_law(self._params, self._torque_command_port.Eval(context),
                          self._sensed_port.Eval(context),
                          context.get_discrete_state_vector().value(), out.get_mutable_value())

    def _update(self, context, state):
        kernel.torque_update(self._bundle_port.Eval(context), self._period,
                             state.get_mutable_discrete_state().get_mutable_value(0))

    def get_torque_command_input_port(self):
        return self._torque_command_port

    def get_sensed_input_port(self):
        return self._sensed_port

    def get_motor_velocity_desired_output_port(self):
        return self._motor_velocity_desired_port

    def get_motor_acceleration_desired_output_port(self):
        return self._motor_acceleration_desired_port

    def get_torque_measured_output_port(self):
        return self._torque_measured_port
