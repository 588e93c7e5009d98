"""ImpedanceLoop: the outermost loop of the series-elastic joints (paper II-A)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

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
        self._any_integrator = bool(self._enabled.any())
        time_constant = nonnegative(configs, "filter_time_constant", "ImpedanceLoop")
        self._alpha = self._period / (self._period + time_constant)
        self._crumbs = breadcrumbs.Breadcrumbs(
            nonnegative(configs, "max_extrapolation", "ImpedanceLoop"))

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
        self._previous_size = n
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        # The law once per tick, shared by the outputs and the update.
        self._law = self.DeclareCacheEntry(
            "law", ValueProducer(allocate=AbstractValue.Make(()).Clone, calc=self._calc_law),
            {self.time_ticket(), self.xd_ticket()}
            | {self.get_input_port(i).ticket() for i in range(self.num_input_ports())})
        law = {self._law.ticket()}

        def output(name, item):
            return self.DeclareVectorOutputPort(
                name, n, lambda c, out: out.SetFromVector(self._law.Eval(c)[item]), law)

        def flag(name, item):
            return self.DeclareVectorOutputPort(
                name, n, lambda c, out: out.SetFromVector(self._law.Eval(c)[item].astype(float)),
                law)

        self._torque_desired_port = output("torque_desired", 0)
        self._acceleration_desired_port = output("acceleration_desired", 1)
        self._feedback_torque_port = output("feedback_torque", 2)
        self._feedback_saturated_port = flag("feedback_saturated", 3)
        self._command_stale_port = flag("command_stale", 4)

    @property
    def period(self) -> float:
        return self._period

    def set_initial_torque(self, context, torque) -> None:
        """Start the smoothing filter at `torque` (N m) instead of 0: a robot switched on
        holding its posture already commands its feedforward and gravity torques."""
        torque = np.asarray(torque, dtype=float)
        if torque.shape != (self._previous_size,) or not np.all(np.isfinite(torque)):
            raise ValueError(f"ImpedanceLoop initial torque = {torque}; need "
                             f"{self._previous_size} finite values (N m)")
        context.SetDiscreteState(self._previous_index, torque)

    def _calc_law(self, context, value):
        """(tau, a_ref, tau_fb, saturated, stale, error, feedback, next breadcrumb state)."""
        xd = context.get_discrete_state()
        q_ref, v_ref, a_ref, stale, crumbs_next = self._crumbs.reference(
            xd.value(self._crumbs_index), self._desired_state_port.Eval(context),
            context.get_time())
        limit = self._torque_limit_port.Eval(context)
        if limit.min() < 0:
            raise ValueError(f"ImpedanceLoop: torque_limit input = {limit}; must be >= 0")
        error = q_ref - self._position_measured_port.Eval(context)
        feedback = (self._stiffness_port.Eval(context) * error
                    + self._damping_port.Eval(context)
                    * (v_ref - self._velocity_measured_port.Eval(context)))
        if self._any_integrator:  # else k_i = 0 and I stays 0
            feedback = feedback + self._ki * xd.value(self._integral_index)
        saturated = np.abs(feedback) > limit
        tau_fb = feedback.clip(-limit, limit)
        raw = (tau_fb + self._torque_feedforward_port.Eval(context)
               + self._gravity_torque_port.Eval(context))
        previous = xd.value(self._previous_index)
        tau = previous + self._alpha * (raw - previous)
        value.set_value((tau, a_ref, tau_fb, saturated, stale, error, feedback, crumbs_next))

    def _update(self, context, discrete_state):
        # discrete_state starts as a copy of the context's: write only what changes.
        tau, _, _, saturated, _, error, feedback, crumbs_next = self._law.Eval(context)
        if crumbs_next is not None:
            discrete_state.set_value(self._crumbs_index, crumbs_next)
        if self._any_integrator:
            winding = saturated & (error * feedback > 0.0)
            step = np.where(self._enabled & ~winding, self._period * error, 0.0)
            discrete_state.set_value(self._integral_index,
                                     discrete_state.value(self._integral_index) + step)
        discrete_state.set_value(self._previous_index, tau)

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
