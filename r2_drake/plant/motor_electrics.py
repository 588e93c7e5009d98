"""MotorElectrics: bridge, q-axis winding and motor friction of every actuator of a plant."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake import layout
from r2_drake.errors import within
from r2_drake.model.actuation import ActuationConfig
from r2_drake.plant.config import ElectricsConfig
from r2_drake.plant.drive_index import actuator_names, drive_index


class MotorElectrics(LeafSystem):
    """Turns bridge voltages into the joint-side torques of a MultibodyPlant's actuators.

    .. pydrake_system::

        name: MotorElectrics
        input_ports:
        - bridge_voltage
        - state
        - bridge_open (optional)
        output_ports:
        - actuation
        - motor_current
        - voltage_saturated
        - applied_voltage

    Ports (n = plant.num_actuators(), actuator-index order): bridge_voltage [V] the q-axis
    voltage commanded to each bridge; state the plant's full state [q, v]; bridge_open 1.0
    where the drive has switched its bridge off (unconnected: every bridge closed). Outputs:
    actuation [N m, JOINT side, on the actuated (motor) coordinate] for the plant's
    actuation input; motor_current [A] the q-axis current i_q at this tick (the phase
    current sensor's input); voltage_saturated 1.0 where |bridge_voltage| > bus voltage (the
    bridge applied +-bus voltage instead), else 0.0; applied_voltage [V] the voltage the
    bridges hold over the last step (what a drive knows it commanded; its plausibility check
    of the phase currents reads it).

    Brushless DC motor in its torque-producing (q-axis) equivalent, motor speed
    w = N * (motor-joint velocity), bridge voltage V = clip(bridge_voltage, +-V_bus):

        L di/dt = V - R i - k_e w

    discretised EXACTLY for V and w held over one period T (a = exp(-R T / L),
    i_inf = (V - k_e w) / R):

        i[k+1] = a i[k] + (1 - a) i_inf
        i_avg  = i_inf + (i[k] - i_inf) (1 - a) L / (R T)      mean current over the period
        actuation = N (k_t i_avg - F_c s_c tanh(w / w_s) - b s_b w)

    so the torque impulse over the period is exact for the held voltage. Friction is motor
    side and explicit (smooth Coulomb of width w_s, plus viscous); s_c, s_b are the plant's
    mismatch factors against the actuation config the controllers believe. Explicit friction
    is stable when its slope F_c s_c / w_s + b s_b is below 2 J_m / T (J_m: rotor inertia,
    which Drake reflects as J_m N^2); the constructor checks this. The rotor inertia itself
    is Drake's (JointActuator rotor inertia and gear ratio), not modelled here.

    An open bridge (every transistor off) leaves the winding only its freewheeling diodes:
    a current flowing returns to the bus, which holds V = -V_bus sign(i) across the winding
    until the current reaches zero (where the step clamps it), and a resting winding stays
    at zero, V = k_e w, unless the back-EMF exceeds the bus (the diodes then conduct: V =
    +-V_bus). The step's mean current with the clamp is the integral to the zero crossing
    t_0 = tau ln((i - i_inf) / -i_inf), (i_inf t_0 + tau i) / T with tau = L / R.

    Update order: a discrete MultibodyPlant (sampled output ports, Drake's default) steps in
    a periodic UNRESTRICTED update, which Drake applies before the tick's discrete updates;
    the current is stepped the same way, so plant and winding both advance from the same
    (x_k, i_k, V_k) and the torque impulse matches the current's own update; the Multi-Loop
    loops update the same way, from that sample. Discrete systems (a ZeroOrderHold, RoboDyn)
    updating at t_k then see (x_k+1, i_k+1). Latency: `actuation` depends on this tick's
    bridge_voltage (direct feedthrough), so the voltage computed from the sample at t_k acts
    over [t_k, t_k+1); `motor_current` is state only.
    """

    def __init__(self, plant, *, actuation: ActuationConfig, config: ElectricsConfig):
        super().__init__()
        within("ElectricsConfig", config.check)  # a system built alone: the class names the field
        if plant.time_step() > 0 and plant.time_step() != config.period:
            raise ValueError(f"MotorElectrics: ElectricsConfig.period = {config.period} s but "
                             f"the plant steps at {plant.time_step()} s; they must be equal "
                             "(the discretisation holds the voltage over one plant step)")
        drives = drive_index(plant, actuator_names(plant), actuation, owner="MotorElectrics")
        n, period = drives.size, config.period
        self._period = period
        self._velocity_index = drives.motor_v
        self._gear = drives.column("gear_ratio")
        self._kt = drives.column("torque_constant")
        self._ke = drives.column("back_emf_constant")
        resistance, inductance = drives.column("resistance"), drives.column("inductance")
        self._inv_r, self._resistance = 1.0 / resistance, resistance
        self._decay = np.exp(-resistance * period / inductance)
        self._mean_factor = (1.0 - self._decay) * inductance / (resistance * period)
        self._bus = drives.column("bus_voltage")
        self._coulomb = config.coulomb_friction_scale * drives.column("coulomb_friction")
        self._viscous = config.viscous_friction_scale * drives.column("viscous_friction")
        self._inv_ws = 1.0 / config.coulomb_velocity_scale
        slope = self._coulomb * self._inv_ws + self._viscous
        limit = 2.0 * drives.column("rotor_inertia") / period
        if np.any(slope >= limit):
            bad = [name for name, s, m in zip(drives.names, slope, limit, strict=True) if s >= m]
            raise ValueError(f"MotorElectrics: friction slope F_c/w_s + b >= 2 J_m / T for "
                             f"{bad}; raise ElectricsConfig.coulomb_velocity_scale = "
                             f"{config.coulomb_velocity_scale} rad/s (explicit friction would "
                             "be unstable)")

        self._bridge_voltage_port = self.DeclareVectorInputPort("bridge_voltage", n)
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._bridge_open_port = self.DeclareVectorInputPort("bridge_open", n)
        self._tau = inductance / resistance
        self._current_index = self.DeclareDiscreteState(n)  # i_q [A]
        self._applied_index = self.DeclareDiscreteState(n)  # V held over the last step [V]
        # Unrestricted, like MultibodyPlant's own step: both are computed from the same
        # pre-update context, BEFORE any discrete update of the tick (see the docstring).
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self._actuation_port = self.DeclareVectorOutputPort(
            "actuation", n, self._calc_actuation,
            {self.xd_ticket(), self._bridge_voltage_port.ticket(), self._state_port.ticket()})
        self._motor_current_port = self.DeclareStateOutputPort(
            "motor_current", self._current_index)  # served by Drake, no Python call
        self._applied_voltage_port = self.DeclareStateOutputPort(
            "applied_voltage", self._applied_index)
        self._voltage_saturated_port = self.DeclareVectorOutputPort(
            "voltage_saturated", n, lambda c, out: out.SetFromVector(
                (np.abs(self._bridge_voltage_port.Eval(c)) > self._bus).astype(float)),
            {self._bridge_voltage_port.ticket()})

    @property
    def period(self) -> float:
        return self._period

    def set_initial_current(self, context, current) -> None:
        """Windings at `current` [A] with the motors at rest, held by the bridges' R i."""
        current = layout.finite_vector(current, self._resistance.size,
                                       "MotorElectrics initial current", "A")
        context.SetDiscreteState(self._current_index, current)
        context.SetDiscreteState(self._applied_index, self._resistance * current)

    def _terms(self, context):
        """(i[k], i_inf, w, V, open) for this tick; open: the open bridges' mask or None."""
        voltage = np.clip(self._bridge_voltage_port.Eval(context), -self._bus, self._bus)
        omega = self._gear * self._state_port.Eval(context)[self._velocity_index]
        current = context.get_discrete_state(self._current_index).value()
        is_open = None
        if self._bridge_open_port.HasValue(context):
            is_open = self._bridge_open_port.Eval(context) != 0.0
            if is_open.any():
                diodes = np.where(current > 0.0, -self._bus, np.where(
                    current < 0.0, self._bus, np.clip(self._ke * omega, -self._bus, self._bus)))
                voltage = np.where(is_open, diodes, voltage)
            else:
                is_open = None
        i_inf = (voltage - self._ke * omega) * self._inv_r
        return current, i_inf, omega, voltage, is_open

    def _crossing(self, current, i_inf, is_open):
        """Where an open bridge's current reaches zero within the step: the mask."""
        step = self._decay * current + (1.0 - self._decay) * i_inf
        return is_open & (current != 0.0) & (np.sign(step) != np.sign(current))

    def _calc_actuation(self, context, output):
        current, i_inf, omega, _, is_open = self._terms(context)
        mean = i_inf + (current - i_inf) * self._mean_factor
        if is_open is not None:
            crossing = self._crossing(current, i_inf, is_open)
            if crossing.any():
                with np.errstate(divide="ignore", invalid="ignore"):
                    t_0 = self._tau * np.log((current - i_inf) / -i_inf)
                    mean = np.where(crossing, (i_inf * t_0 + self._tau * current)
                                    / self._period, mean)
        friction = self._coulomb * np.tanh(omega * self._inv_ws) + self._viscous * omega
        output.SetFromVector(self._gear * (self._kt * mean - friction))

    def _update(self, context, state):
        current, i_inf, _, voltage, is_open = self._terms(context)
        step = self._decay * current + (1.0 - self._decay) * i_inf
        if is_open is not None:
            step = np.where(self._crossing(current, i_inf, is_open), 0.0, step)
        state.get_mutable_discrete_state(self._current_index).SetFromVector(step)
        state.get_mutable_discrete_state(self._applied_index).SetFromVector(voltage)

    def get_bridge_voltage_input_port(self):
        return self._bridge_voltage_port

    def get_state_input_port(self):
        return self._state_port

    def get_bridge_open_input_port(self):
        return self._bridge_open_port

    def get_actuation_output_port(self):
        return self._actuation_port

    def get_motor_current_output_port(self):
        return self._motor_current_port

    def get_applied_voltage_output_port(self):
        return self._applied_voltage_port

    def get_voltage_saturated_output_port(self):
        return self._voltage_saturated_port
