"""VelocityLoop: motor velocity to desired q-axis current, with the virtual hardstop."""

import numpy as np

from r2_drake import layout
from r2_drake.multiloop.bundle_loop import BundleLoop
from r2_drake.multiloop.config import (
    ActuatorModel,
    VelocityLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
)
from r2_drake.multiloop.kernels import velocity as kernel


class VelocityLoop(BundleLoop):
    """Tracks the desired motor velocity of N joints from the motor encoders (paper II-A).

    .. pydrake_system::

        name: VelocityLoop
        input_ports:
        - velocity_command
        - encoder
        - sensed
        output_ports:
        - bundle
        - current_desired
        - velocity_limited
        - hardstop_active

    Ports (n joints, MOTOR side): velocity_command, the bundle of the TorqueLoop (series
    elastic) or the PositionLoop (`layout.velocity_command`), of which
    motor_velocity_desired [rad/s] and motor_acceleration_desired [rad/s^2]; encoder
    (`layout.encoder`) of which motor_position [rad] (= gear_ratio * the joint-side motor
    coordinate, zero at the joint's zero); sensed (`layout.sensed`) of which motor_velocity
    [rad/s]. Output bundle (`layout.velocity`), read by the CurrentLoop and this loop's
    update; its named fields (not on the 5 kHz path): current_desired [A] q-axis;
    velocity_limited and hardstop_active: 1.0 where the speed limit or the virtual hardstop
    changed this tick's command, else 0.0.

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
    describes w_ref). F_c, b, J, k_t are the controller's belief (`ActuatorModel`). The bundle
    is direct feedthrough (see `r2_drake/multiloop/__init__.py` for the one-tick chain).
    """

    def __init__(self, configs: list[VelocityLoopConfig], actuators: ActuatorModel, *,
                 series_elastic: bool):
        super().__init__(common_period(configs, "VelocityLoop"))
        n = check_size(actuators, configs, "VelocityLoop")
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
        self._inv_smoothing = 1.0 / smoothing
        self._params = layout.table(  # kernels.velocity's: reference and law
            layout.VELOCITY_PARAMS,
            speed_limit=actuators.gear_ratio * actuators.velocity_limit,
            gear_ratio=actuators.gear_ratio, twice_deceleration=2.0 * deceleration,
            upper=actuators.position_upper - margin, lower=actuators.position_lower + margin,
            kp=nonnegative(configs, "kp", "VelocityLoop"),
            ki=nonnegative(configs, "ki", "VelocityLoop"),
            coulomb=friction * actuators.coulomb_friction,
            viscous=friction * actuators.viscous_friction,
            inertia=stack(configs, "inertia_feedforward") * actuators.rotor_inertia,
            inverse_torque_constant=1.0 / actuators.torque_constant)
        self._current_limit = actuators.current_limit
        self._n = n
        self._w_ref = layout.velocity(n).slice("error")  # holds w_ref until the law ends

        self._velocity_command_port = self.DeclareVectorInputPort(
            "velocity_command", layout.velocity_command(n, series_elastic).size)
        self._encoder_port = self.DeclareVectorInputPort("encoder", layout.encoder(n).size)
        self._sensed_port = self.DeclareVectorInputPort(
            "sensed", layout.sensed(n, series_elastic).size)
        self.DeclareDiscreteState(n)  # integral of e [rad, motor]
        self._declare_update()
        tickets = {self.xd_ticket(), self._velocity_command_port.ticket(),
                   self._encoder_port.ticket(), self._sensed_port.ticket()}
        ports = self._declare_bundle(layout.velocity(n), tickets, (
            "current_desired", "velocity_limited", "hardstop_active"))
        self._current_desired_port = ports["current_desired"]
        self._velocity_limited_port = ports["velocity_limited"]
        self._hardstop_active_port = ports["hardstop_active"]

    def set_initial_current(self, context, current) -> None:
        """Start the integrator where, at rest (zero speed error), the loop commands
        `current` [A]: a drive switched on holding a load already carries its current.
        Joints with ki = 0 cannot hold a current without an error; theirs stays 0."""
        current = layout.finite_vector(current, self._n, "VelocityLoop initial current", "A")
        ki = self._params[layout.VELOCITY_PARAMS.ki]
        inv_kt = self._params[layout.VELOCITY_PARAMS.inverse_torque_constant]
        state = context.get_mutable_discrete_state_vector().get_mutable_value()
        state[:] = np.divide(current, ki * inv_kt, out=np.zeros(self._n), where=ki > 0)

    def _calc_bundle(self, context, out):
        command = self._velocity_command_port.Eval(context)
        bundle = out.get_mutable_value()
        kernel.velocity_reference(self._params, command, self._encoder_port.Eval(context),
                                  bundle)
        # numpy's tanh (the kernel's libm tanh differs in the last bit).
        tanh_ref = np.tanh(bundle[self._w_ref] * self._inv_smoothing)
        kernel.velocity_law(self._params, command, self._sensed_port.Eval(context),
                            context.get_discrete_state_vector().value(), tanh_ref, bundle)

    def _update(self, context, state):
        kernel.velocity_update(self._bundle_port.Eval(context), self._current_limit,
                               self._period,
                               state.get_mutable_discrete_state().get_mutable_value(0))

    def get_velocity_command_input_port(self):
        return self._velocity_command_port

    def get_encoder_input_port(self):
        return self._encoder_port

    def get_sensed_input_port(self):
        return self._sensed_port

    def get_current_desired_output_port(self):
        return self._current_desired_port

    def get_velocity_limited_output_port(self):
        return self._velocity_limited_port

    def get_hardstop_active_output_port(self):
        return self._hardstop_active_port
