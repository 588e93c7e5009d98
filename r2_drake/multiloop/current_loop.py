"""CurrentLoop: the innermost Multi-Loop loop, q-axis current to bridge voltage (paper II-A)."""

import numpy as np

from r2_drake import layout
from r2_drake.multiloop.bundle_loop import BundleLoop
from r2_drake.multiloop.config import (
    ActuatorModel,
    CurrentLoopConfig,
    VelocityLoopConfig,
    check_size,
    common_period,
    nonnegative,
    positive,
    stack,
)
from r2_drake.multiloop.kernels import current as kernel


class CurrentLoop(BundleLoop):
    """Tracks the desired torque-producing current of N brushless motors.

    .. pydrake_system::

        name: CurrentLoop
        input_ports:
        - current_command
        - phase_currents
        - encoder
        - sensed
        - applied_voltage
        output_ports:
        - bundle
        - voltage
        - voltage_saturated
        - current_limited
        - joint_fault
        - bridge_open

    Ports (n joints): current_command, the VelocityLoop's bundle (`layout.velocity`), of
    which current_desired [A] q-axis; phase_currents (`layout.phase_currents`) [A] the two
    sensed bridge phases (convention: `phase_currents.py`); encoder (`layout.encoder`) of
    which electrical_angle [rad] = pole_pairs * motor angle; sensed (`layout.sensed`) of
    which motor_velocity [rad/s, motor side]. Output bundle (`layout.current`), whose first
    field is the voltage [V], the q-axis bridge voltage command (d-axis commanded 0), read by
    the plant side and this loop's update. Named fields (not on the 5 kHz path): voltage;
    voltage_saturated and current_limited: 1.0 where the bus voltage or the current limit
    clipped this tick's value, else 0.0; joint_fault (codes: `layout.current`) and
    bridge_open (1.0 where the bridge is open), see "Drive safety".

    Equations (T = period; R, L, k_e the controller's belief (`ActuatorModel`); a = exp(-R T
    / L): the bridge holds the voltage over one period, so the believed winding is exactly
    i[k+1] = a i[k] + (1 - a)(v - k_e omega) / R, as in `r2_drake/plant/motor_electrics.py`):

        i_cmd = clip(current_desired, +-current_limit)                current limiting
        i_hat = the measured i_q (Clarke/Park of the phases), or for sensorless joints the
                model's prediction p (below)
        v_ff  = R (i_cmd - a i_hat) / (1 - a) + k_e omega     deadbeat: i[k+1] = i_cmd
        e     = i_cmd - i_hat        (0 for sensorless joints: feedforward only)
        v     = clip(v_ff + kp e + ki I, +-bus_voltage)
        I    += T (c - i_hat)        at each tick, c the last tick's i_cmd, except while v is
                                     saturated and that pushes it further (anti-windup)
        p    <- a i_hat + (1 - a)(v - k_e omega) / R       the model's current at the next tick

    The feedforward is the held voltage that takes the believed winding from i_hat to i_cmd
    in one tick, so a step does not overshoot when the belief is right; its a R / (1 - a) on
    i_hat already is a deadbeat proportional feedback, which kp only adds to (the gains file
    uses kp = 0). The integral removes what the model misses (a wrong R or L): it steps with
    i_cmd[k-1] - i[k], the error the last held voltage left (the state keeps the command),
    zero on a step with a right belief. (Stepping with e = i_cmd[k] - i[k] would integrate
    every command step as well.)
    With the feedforward off (electrical_feedforward false) the loop is a plain PI.
    Sensorless joints ("can also be used without direct current sensing") run the same model
    on their own prediction p, which includes the bus-voltage clipping. The phase inputs are not
    evaluated when every joint is sensorless (nor declared as prerequisites: no feedthrough
    from them); current_limited depends on current_desired only.

    Drive safety (as the motor drivers' firmware; thresholds in `CurrentLoopConfig`):

    - non-finite input (a NaN or infinite command, motor speed, phase current or angle, or
      with sensor_check a position: a sensor fault upstream): fault 2;
    - over-current: the measured current vector |i_dq| (angle-free: the phase magnitude, so a
      wrong commutation angle cannot hide it; running sensorless, the larger of it and the
      model's estimate) above trip_current_ratio x current_limit for trip_time: fault 1;
    - sensor plausibility (sensor_check; the plant steps q[k+1] = q[k] + T v[k+1], so with
      healthy sensors each residual is only their resolution): the motor encoder against the
      leaky integral of the motor speed (4), against link position + spring deflection
      (5), the link position against the integrated link speed (6), for sensor_time;
    - phase plausibility (applied_voltage connected): the measured (i_q, i_d) against the
      winding model's (p, 0) predicted from the last estimate, an observer that leans toward
      believed measurements with the time constant observer_time: fault 3, sensorless on
      the model from then on, still driving (the paper's mode without current sensing; it
      needs neither the phases nor the angle).

    Faults 1, 2, 4, 5, 6 open the bridge (safe torque off): voltage 0 and `bridge_open` 1.0
    from that tick on (MotorElectrics then lets the winding current die through the
    freewheeling diodes), the integrator and model held, the fault latched in the state until
    the context is reset. So a sensor NaN never reaches the plant, and a runaway current is
    cut within trip_time (+ one tick). The joint goes limp; the Trajectory Monitor stops the
    others.

    Firmware order: the bundle is a direct-feedthrough function of this tick's inputs and the
    state (I, p, the held command, the checks') left by the previous tick, so the whole
    Multi-Loop chain is one algebraic evaluation per tick. The voltage must be latched ONCE
    downstream: a discrete plant stepping at `period` samples it, or put a
    `VoltageLatch(period)` in front of a continuous (or faster-stepping) plant. See
    `r2_drake/multiloop/__init__.py`.
    """

    def __init__(self, configs: list[CurrentLoopConfig], actuators: ActuatorModel, *,
                 series_elastic: bool, coulomb_smoothing=None):
        super().__init__(common_period(configs, "CurrentLoop"))
        n = check_size(actuators, configs, "CurrentLoop")
        sensed = stack(configs, "current_feedback").astype(bool)
        self._any_sensed = bool(sensed.any())
        self._all_sensed = bool(sensed.all())
        feedforward = stack(configs, "electrical_feedforward")
        resistance = actuators.resistance
        decay = np.exp(-resistance * self._period / actuators.inductance)  # a
        gain = (1.0 - decay) / resistance  # (1 - a) / R [A/V]
        self._params = layout.table(  # kernels.current.current_law's
            layout.CURRENT_PARAMS, current_limit=actuators.current_limit,
            kp=nonnegative(configs, "kp", "CurrentLoop"),
            ki=nonnegative(configs, "ki", "CurrentLoop"), sensed=sensed.astype(float),
            decay=decay, gain=gain, feedforward_gain=feedforward / gain,
            back_emf=actuators.back_emf_constant,
            back_emf_feedforward=feedforward * actuators.back_emf_constant,
            bus_voltage=actuators.bus_voltage,
            trip_current=positive(configs, "trip_current_ratio", "CurrentLoop")
            * actuators.current_limit,
            trip_ticks=self._ticks(configs, "trip_time"),
            plausibility_tolerance=positive(configs, "plausibility_ratio", "CurrentLoop")
            * actuators.current_limit,
            plausibility_ticks=self._ticks(configs, "plausibility_time"),
            sensor_check=stack(configs, "sensor_check"), gear_ratio=actuators.gear_ratio,
            speed_tolerance=positive(configs, "speed_tolerance", "CurrentLoop"),
            position_tolerance=positive(configs, "position_tolerance", "CurrentLoop"),
            leak=np.exp(-self._period / positive(configs, "check_window", "CurrentLoop")),
            sensor_ticks=self._ticks(configs, "sensor_time"), period=np.full(n, self._period),
            observer_gain=1.0 - np.exp(
                -self._period / positive(configs, "observer_time", "CurrentLoop")),
            **self._torque_check_rows(configs, actuators, series_elastic, coulomb_smoothing))
        self._series_elastic = series_elastic
        self._current_limit = actuators.current_limit
        self._no_phases = np.zeros(n)  # read in place of the phases when all are sensorless
        self._phase_a = layout.phase_currents(n).slice("phase_current_a")
        self._current_desired = layout.velocity(n).slice("current_desired")
        self._phase_b = layout.phase_currents(n).slice("phase_current_b")
        self._n = n

        self._current_command_port = self.DeclareVectorInputPort(
            "current_command", layout.velocity(n).size)
        self._phase_currents_port = self.DeclareVectorInputPort(
            "phase_currents", layout.phase_currents(n).size)
        self._encoder_port = self.DeclareVectorInputPort("encoder", layout.encoder(n).size)
        self._sensed_port = self.DeclareVectorInputPort(
            "sensed", layout.sensed(n, series_elastic).size)
        # [integral of e (n) [A s] where any joint is sensed, p the model's i_q (n) [A] where
        # any is sensorless, then `layout.CURRENT_STATE` (n each): ticks over the trip
        # current, joint fault, the current estimate [A] and motor speed [rad/s] the update
        # saw, ticks of implausible phases, ticks of implausible sensors, the motor [rad]
        # and link [rad] residuals, the motor encoder and link positions [rad] of the last
        # tick, primed, the torque check's filtered residual [N m] and ticks, the command
        # i_cmd the law held [A]]
        self._safety = n * (self._any_sensed + (not self._all_sensed))
        self.DeclareDiscreteState(self._safety + layout.per_joint(layout.CURRENT_STATE, n).size)
        # The bridges' applied voltage (MotorElectrics.applied_voltage): read by the update's
        # plausibility check only; unconnected, the phases are not checked.
        self._applied_voltage_port = self.DeclareVectorInputPort("applied_voltage", n)
        # Whether it is connected: decided at the first update (a diagram's connections are
        # fixed once it is built), not asked of the port at every 5 kHz tick.
        self._check = None
        self._declare_update()
        inputs = [self._current_command_port, self._sensed_port]
        if self._any_sensed:  # no feedthrough from the phases of sensorless drives
            inputs += [self._phase_currents_port, self._encoder_port]
        tickets = {self.xd_ticket()} | {port.ticket() for port in inputs}
        ports = self._declare_bundle(layout.current(n), tickets, (
            "voltage", "voltage_saturated", "joint_fault", "bridge_open"))
        self._bridge_open_port = ports["bridge_open"]
        self._voltage_port = ports["voltage"]
        self._voltage_saturated_port = ports["voltage_saturated"]
        self._joint_fault_port = ports["joint_fault"]
        self._current_limited_port = self.DeclareVectorOutputPort(
            "current_limited", n, self._calc_current_limited,
            {self._current_command_port.ticket()})

    def _ticks(self, configs, field: str) -> np.ndarray:
        """The config's time `field` [s] in whole ticks, at least one."""
        return np.maximum(np.round(positive(configs, field, "CurrentLoop") / self._period),
                          1.0)

    def _torque_check_rows(self, configs, actuators, series_elastic, coulomb_smoothing):
        """The torque check's rows of the kernel's parameters (`kernels.current.current_law`)
        by name; spring_stiffness k_s = 0 where the check is off: rigid joints, or
        sensor_check off."""
        n, gear = actuators.size, actuators.gear_ratio
        smoothing = np.full(n, VelocityLoopConfig.coulomb_smoothing_velocity) \
            if coulomb_smoothing is None else np.asarray(coulomb_smoothing, dtype=float)
        if smoothing.shape != (n,) or not np.all(smoothing > 0):
            raise ValueError(f"CurrentLoop: coulomb_smoothing = {smoothing}; allowed: {n} "
                             "values (one per joint), each > 0 [rad/s, motor side]")
        on = stack(configs, "sensor_check") * float(series_elastic)
        motor_torque = actuators.torque_constant * gear
        return dict(
            spring_stiffness=on * actuators.spring_stiffness, motor_torque=motor_torque,
            coulomb=gear * actuators.coulomb_friction, inverse_smoothing=1.0 / smoothing,
            viscous=gear * actuators.viscous_friction,
            inertia_rate=gear * actuators.rotor_inertia / self._period,
            torque_decay=np.exp(
                -self._period / positive(configs, "torque_filter_time", "CurrentLoop")),
            torque_tolerance=positive(configs, "torque_tolerance_ratio", "CurrentLoop")
            * motor_torque * actuators.current_limit,
            torque_ticks=self._ticks(configs, "torque_check_time"))

    def set_initial_current(self, context, current) -> None:
        """Start with the winding believed at `current` [A] (the sensorless prediction and
        the last estimate), the motor at rest: the deadbeat feedforward then holds it with
        the integrator at 0 when the belief's resistance is the winding's."""
        n = self._n
        current = layout.finite_vector(current, n, "CurrentLoop initial current", "A")
        state = context.get_mutable_discrete_state_vector().get_mutable_value()
        if not self._all_sensed:  # the prediction p, after the integral where any is sensed
            start = n if self._any_sensed else 0
            state[start:start + n] = current
        safety = layout.per_joint(layout.CURRENT_STATE, n)
        rest = state[self._safety:]
        rest[safety.slice("estimate")] = current
        rest[safety.slice("speed")] = 0.0
        rest[safety.slice("command")] = np.clip(current, -self._current_limit,
                                                self._current_limit)

    def _calc_bundle(self, context, out):
        if self._any_sensed:
            phases = self._phase_currents_port.Eval(context)
            phase_a, phase_b = phases[self._phase_a], phases[self._phase_b]
            encoder = self._encoder_port.Eval(context)
        else:
            phase_a = phase_b = encoder = self._no_phases
        kernel.current_law(self._params, self._current_command_port.Eval(context),
                           self._sensed_port.Eval(context), phase_a, phase_b, encoder,
                           context.get_discrete_state_vector().value(), self._any_sensed,
                           self._all_sensed, self._series_elastic, out.get_mutable_value())

    def _calc_current_limited(self, context, out):
        desired = self._current_command_port.Eval(context)[self._current_desired]
        out.SetFromVector((np.abs(desired) > self._current_limit).astype(float))

    def _update(self, context, state):
        if self._check is None:
            self._check = self._any_sensed and self._applied_voltage_port.HasValue(context)
        check = self._check
        kernel.current_update(self._params, self._bundle_port.Eval(context),
                              self._applied_voltage_port.Eval(context) if check
                              else self._no_phases, check, self._any_sensed,
                              self._all_sensed, self._period,
                              state.get_mutable_discrete_state().get_mutable_value(0))

    def get_applied_voltage_input_port(self):
        return self._applied_voltage_port

    def get_current_command_input_port(self):
        return self._current_command_port

    def get_phase_currents_input_port(self):
        return self._phase_currents_port

    def get_encoder_input_port(self):
        return self._encoder_port

    def get_sensed_input_port(self):
        return self._sensed_port

    def get_voltage_output_port(self):
        return self._voltage_port

    def get_voltage_saturated_output_port(self):
        return self._voltage_saturated_port

    def get_current_limited_output_port(self):
        return self._current_limited_port

    def get_joint_fault_output_port(self):
        return self._joint_fault_port

    def get_bridge_open_output_port(self):
        return self._bridge_open_port
