"""ImpedanceLoop: the outermost loop of the series-elastic joints (paper II-A)."""

import numpy as np

from r2_drake import layout
from r2_drake.multiloop.bundle_loop import BundleLoop
from r2_drake.multiloop.config import (
    ImpedanceLoopConfig,
    common_period,
    nonnegative,
    stack,
    stop_deceleration,
)
from r2_drake.multiloop.kernels import breadcrumb
from r2_drake.multiloop.kernels import impedance as kernel


class ImpedanceLoop(BundleLoop):
    """Joint impedance of N series-elastic joints, parameters updated in real time by RoboDyn.

    .. pydrake_system::

        name: ImpedanceLoop
        input_ports:
        - sensed
        - desired_state
        - dynamics
        output_ports:
        - bundle
        - torque_desired
        - acceleration_desired
        - feedback_torque
        - feedback_saturated
        - command_stale

    Ports (joint side, n joints): sensed (`layout.sensed`, series-elastic: 4n) the drivers'
    signals, of which position [rad] and velocity [rad/s] of the LINK; desired_state (2n) =
    [q_cmd, v_cmd] [rad, rad/s], RoboDyn's 50 Hz breadcrumbs; dynamics (`layout.dynamics`,
    5n) RoboDyn's stiffness [N m/rad], damping [N m s/rad], torque_limit [N m] (>= 0, bounds
    the feedback part), torque_feedforward and gravity_torque [N m] (paper II-B). Output
    bundle (`layout.impedance`): the whole law, read by the TorqueLoop and this loop's
    update. The named outputs are fields of it (not on the 5 kHz path): torque_desired [N m];
    acceleration_desired [rad/s^2] the reference acceleration (TorqueLoop feedforward);
    feedback_torque [N m] the saturated feedback part; feedback_saturated and command_stale
    1.0 where the torque limit clipped the feedback / the command link is lost and the
    reference brakes to rest at `deceleration` (rad/s^2 per joint, joint side: the drive's
    hardstop_deceleration; see `kernels.breadcrumb.breadcrumb_reference`), else 0.0.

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

    def __init__(self, configs: list[ImpedanceLoopConfig], deceleration=None):
        super().__init__(common_period(configs, "ImpedanceLoop"))
        n = len(configs)
        self._n = n
        enabled = stack(configs, "integrator_enabled")
        time_constant = nonnegative(configs, "filter_time_constant", "ImpedanceLoop")
        max_extrapolation = nonnegative(configs, "max_extrapolation", "ImpedanceLoop")
        self._params = layout.table(  # kernels.impedance.impedance_law's
            layout.IMPEDANCE_PARAMS, max_extrapolation=max_extrapolation,
            ki=enabled * nonnegative(configs, "ki", "ImpedanceLoop"),
            smoothing=self._period / (self._period + time_constant))
        self._max_extrapolation = self._params[layout.IMPEDANCE_PARAMS.max_extrapolation].copy()
        self._deceleration = stop_deceleration(deceleration, n, "ImpedanceLoop")
        self._enabled = enabled.astype(bool)
        self._any_integrator = bool(self._enabled.any())
        self._scratch = np.zeros(layout.reference(n).size)  # consumed within one law call
        self._crumbs = layout.crumbs_size(n)
        self._state = layout.per_joint(layout.IMPEDANCE_STATE, n)  # after the breadcrumbs

        self._sensed_port = self.DeclareVectorInputPort(
            "sensed", layout.sensed(n, series_elastic=True).size)
        self._desired_state_port = self.DeclareVectorInputPort(
            "desired_state", layout.desired_state(n).size)
        self._dynamics_port = self.DeclareVectorInputPort("dynamics", layout.dynamics(n).size)
        # [breadcrumbs, `layout.IMPEDANCE_STATE`: integral of e (n) [rad s], tau at the last
        # tick (n) [N m], then the last finite dynamics packet (as the input)]
        self.DeclareDiscreteState(np.zeros(
            self._crumbs + self._state.size + layout.dynamics(n).size))
        self._declare_update()
        tickets = {self.time_ticket(), self.xd_ticket(), self._sensed_port.ticket(),
                   self._desired_state_port.ticket(), self._dynamics_port.ticket()}
        ports = self._declare_bundle(layout.impedance(n), tickets, (
            "torque_desired", "acceleration_desired", "feedback_torque",
            "feedback_saturated", "command_stale"))
        self._torque_desired_port = ports["torque_desired"]
        self._acceleration_desired_port = ports["acceleration_desired"]
        self._feedback_torque_port = ports["feedback_torque"]
        self._feedback_saturated_port = ports["feedback_saturated"]
        self._command_stale_port = ports["command_stale"]

    def set_initial_torque(self, context, torque) -> None:
        """Start the smoothing filter at `torque` (N m) instead of 0: a robot switched on
        holding its posture already commands its feedforward and gravity torques."""
        state = context.get_mutable_discrete_state_vector().get_mutable_value()
        state[self._crumbs:][self._state.slice("previous_torque")] = layout.finite_vector(
            torque, self._n, "ImpedanceLoop initial torque", "N m")

    def _calc_bundle(self, context, out):
        dynamics = self._dynamics_port.Eval(context)
        state = context.get_discrete_state_vector().value()
        breadcrumb.breadcrumb_reference(state, self._desired_state_port.Eval(context),
                                        context.get_time(), self._max_extrapolation,
                                        self._deceleration, self._scratch, 0)
        if not kernel.impedance_law(self._params, self._sensed_port.Eval(context), dynamics,
                                    state, self._any_integrator, self._scratch,
                                    out.get_mutable_value()):
            limit = layout.dynamics(self._n).get(dynamics, "torque_limit")
            raise ValueError(f"ImpedanceLoop: torque_limit input = {limit}; must be >= 0")

    def _update(self, context, state):
        kernel.impedance_update(self._params, self._bundle_port.Eval(context),
                                self._dynamics_port.Eval(context), self._enabled,
                                self._period, self._any_integrator,
                                state.get_mutable_discrete_state().get_mutable_value(0))

    def get_sensed_input_port(self):
        return self._sensed_port

    def get_desired_state_input_port(self):
        return self._desired_state_port

    def get_dynamics_input_port(self):
        return self._dynamics_port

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
