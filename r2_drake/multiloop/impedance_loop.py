"""ImpedanceLoop: the outermost loop of the series-elastic joints (paper II-A)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.multiloop import breadcrumbs
from r2_drake.multiloop.config import ImpedanceLoopConfig, common_period, nonnegative, stack


class ImpedanceLoop(LeafSystem):
    """Joint impedance of N series-elastic joints, parameters updated in real time by RoboDyn.

    .. pydrake_system::

        name: ImpedanceLoop
        input_ports:
        - position_measured
        - velocity_measured
        - desired_state
        - stiffness
        - damping
        - torque_limit
        - torque_feedforward
        - gravity_torque
        output_ports:
        - torque_desired
        - acceleration_desired
        - feedback_torque
        - feedback_saturated
        - command_stale

    Ports (size N unless noted, joint side): position_measured [rad], velocity_measured
    [rad/s] of the LINK (motor / N - spring_deflection); desired_state (2N) = [q_cmd, v_cmd]
    [rad, rad/s], RoboDyn's 50 Hz breadcrumbs; stiffness [N m/rad], damping [N m s/rad],
    torque_limit [N m] (>= 0, bounds the feedback part), torque_feedforward and
    gravity_torque [N m] (paper II-B). Outputs: torque_desired [N m] to the TorqueLoop;
    acceleration_desired [rad/s^2] the reference acceleration (TorqueLoop feedforward);
    feedback_torque [N m] the saturated feedback part; feedback_saturated and command_stale
    1.0 where the torque limit clipped the feedback / the breadcrumbs are too old to
    extrapolate (see `breadcrumbs.py`), else 0.0.

    Equations (T = period; q_ref, v_ref, a_ref extrapolated from the breadcrumbs):

        e      = q_ref - q,   de = v_ref - qdot
        tau_fb = sat_{torque_limit}(k e + d de + k_i I)           the limit bounds feedback only
        tau_r  = tau_fb + tau_ff + tau_gravity
        tau    = tau[k-1] + T / (T + T_f) (tau_r - tau[k-1])       first-order smoothing, T_f
        I     += T e    at each tick if integrator_enabled, except while saturated and e
                        pushes further (anti-windup)

    The smoothing is a convex combination, so |tau - tau_ff - tau_gravity| stays within the
    limit once the feedforwards settle; it starts from tau = 0. Direct feedthrough: a
    position sample changes torque_desired in the same tick (see `__init__.py`).
    """

    def __init__(self, configs: list[ImpedanceLoopConfig]):
        super().__init__()
        self._period = common_period(configs, "ImpedanceLoop")
        n = len(configs)
        enabled = stack(configs, "integrator_enabled")
        self._ki = enabled * nonnegative(configs, "ki", "ImpedanceLoop")
        self._enabled = enabled.astype(bool)
        time_constant = nonnegative(configs, "filter_time_constant", "ImpedanceLoop")
        self._alpha = self._period / (self._period + time_constant)
        self._max_extrapolation = nonnegative(configs, "max_extrapolation", "ImpedanceLoop")

        self._position_measured_port = self.DeclareVectorInputPort("position_measured", n)
        self._velocity_measured_port = self.DeclareVectorInputPort("velocity_measured", n)
        self._desired_state_port = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._stiffness_port = self.DeclareVectorInputPort("stiffness", n)
        self._damping_port = self.DeclareVectorInputPort("damping", n)
        self._torque_limit_port = self.DeclareVectorInputPort("torque_limit", n)
        self._torque_feedforward_port = self.DeclareVectorInputPort("torque_feedforward", n)
        self._gravity_torque_port = self.DeclareVectorInputPort("gravity_torque", n)
        self._crumbs_index = self.DeclareDiscreteState(breadcrumbs.initial_state(n))
        self._integral_index = self.DeclareDiscreteState(n)  # integral of e [rad s]
        self._previous_index = self.DeclareDiscreteState(n)  # tau at the last tick [N m]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

        def output(name, item):
            return self.DeclareVectorOutputPort(
                name, n, lambda c, out: out.SetFromVector(self._compute(c)[item]))

        self._torque_desired_port = output("torque_desired", 0)
        self._acceleration_desired_port = output("acceleration_desired", 1)
        self._feedback_torque_port = output("feedback_torque", 2)
        self._feedback_saturated_port = output("feedback_saturated", 3)
        self._command_stale_port = output("command_stale", 4)

    @property
    def period(self) -> float:
        return self._period

    def _compute(self, context):
        """(tau, a_ref, tau_fb, saturated, stale, next integral, next breadcrumb state)."""
        q_ref, v_ref, a_ref, stale, crumbs_next = breadcrumbs.reference(
            context.get_discrete_state(self._crumbs_index).value(),
            self._desired_state_port.Eval(context), context.get_time(),
            self._max_extrapolation)
        limit = self._torque_limit_port.Eval(context)
        if np.any(limit < 0):
            raise ValueError(f"ImpedanceLoop: torque_limit input = {limit}; must be >= 0")
        error = q_ref - self._position_measured_port.Eval(context)
        d_error = v_ref - self._velocity_measured_port.Eval(context)
        integral = context.get_discrete_state(self._integral_index).value()
        feedback = (self._stiffness_port.Eval(context) * error
                    + self._damping_port.Eval(context) * d_error + self._ki * integral)
        saturated = np.abs(feedback) > limit
        tau_fb = np.clip(feedback, -limit, limit)
        raw = (tau_fb + self._torque_feedforward_port.Eval(context)
               + self._gravity_torque_port.Eval(context))
        previous = context.get_discrete_state(self._previous_index).value()
        tau = previous + self._alpha * (raw - previous)
        winding = saturated & (error * feedback > 0.0)
        integral_step = np.where(self._enabled & ~winding, self._period * error, 0.0)
        return (tau, a_ref, tau_fb, saturated.astype(float), stale.astype(float),
                integral + integral_step, crumbs_next)

    def _update(self, context, discrete_state):
        tau, _, _, _, _, integral, crumbs_next = self._compute(context)
        discrete_state.get_mutable_vector(self._crumbs_index).SetFromVector(crumbs_next)
        discrete_state.get_mutable_vector(self._integral_index).SetFromVector(integral)
        discrete_state.get_mutable_vector(self._previous_index).SetFromVector(tau)

    def get_position_measured_input_port(self):
        return self._position_measured_port

    def get_velocity_measured_input_port(self):
        return self._velocity_measured_port

    def get_desired_state_input_port(self):
        return self._desired_state_port

    def get_stiffness_input_port(self):
        return self._stiffness_port

    def get_damping_input_port(self):
        return self._damping_port

    def get_torque_limit_input_port(self):
        return self._torque_limit_port

    def get_torque_feedforward_input_port(self):
        return self._torque_feedforward_port

    def get_gravity_torque_input_port(self):
        return self._gravity_torque_port

    def get_torque_desired_output_port(self):
        return self._torque_desired_port

    def get_acceleration_desired_output_port(self):
        return self._acceleration_desired_port

    def get_feedback_torque_output_port(self):
        return self._feedback_torque_port

    def get_feedback_saturated_output_port(self):
        return self._feedback_saturated_port

    def get_command_stale_output_port(self):
        return self._command_stale_port
