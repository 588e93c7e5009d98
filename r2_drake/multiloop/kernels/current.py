"""The CurrentLoop's law (with the drive's safety checks) and update, compiled."""

import math

import numpy as np

from r2_drake import layout
from r2_drake.layout import CURRENT as B
from r2_drake.layout import CURRENT_PARAMS as P
from r2_drake.layout import CURRENT_STATE as S
from r2_drake.layout import ENCODER, SENSED, VELOCITY
from r2_drake.multiloop.kernels import JIT

_INV_SQRT3 = 1.0 / np.sqrt(3.0)


@JIT
def q_current_from_phases(i_a, i_b, theta_e):
    """`phase_currents.q_current_from_phases` on floats (the CurrentLoop's Clarke/Park)."""
    i_beta = (i_a + 2.0 * i_b) * _INV_SQRT3
    return -i_a * np.sin(theta_e) + i_beta * np.cos(theta_e)


@JIT
def d_current_from_phases(i_a, i_b, theta_e):
    """The d-axis current of the same Park transform: 0 while the commutation angle is right
    (the drive commands i_d = 0), so a large one means a wrong angle or a wrong phase."""
    i_beta = (i_a + 2.0 * i_b) * _INV_SQRT3
    return i_a * np.cos(theta_e) + i_beta * np.sin(theta_e)


def _clip(value, low, high):
    """np.clip's result for finite bounds low <= high (a copy per module: see `kernels`)."""
    return low if value < low else (high if value > high else value)


_clip = JIT(_clip)


@JIT
def _winding_step(p, i, current, voltage, omega):
    """Joint i's believed winding one tick on, the voltage held over it: i[k+1] = a i[k] +
    (1 - a)(v - k_e w) / R (the sensorless prediction, the phase check's prediction and the
    estimate a joint gone sensorless reads)."""
    return p[P.decay, i] * current + p[P.gain, i] * (voltage - p[P.back_emf, i] * omega)


@JIT
def current_law(p, command, sensed, phase_a, phase_b, encoder, state, any_sensed, all_sensed,
                series_elastic, out):
    """CurrentLoop. p rows (`layout.CURRENT_PARAMS`): current_limit, kp, ki, sensed (1/0),
    decay a, gain (1-a)/R, feedforward_gain R/(1-a) (0 without feedforward), back_emf k_e,
    back_emf_feedforward (k_e, or 0), bus_voltage, trip_current, trip_ticks,
    plausibility_tolerance [A], plausibility_ticks, sensor_check (1/0), gear_ratio,
    speed_tolerance [rad, motor], position_tolerance [rad, joint], leak (the residuals' per
    tick), sensor_ticks, period [s], observer_gain (the current observer's per tick,
    `current_update`); the torque check (`_torque_check`, spring_stiffness 0: off):
    spring_stiffness k_s, motor_torque k_t N, coulomb N F_c, inverse_smoothing 1 / w_s,
    viscous N b, inertia_rate N J_m / T, torque_decay (its filter's per tick),
    torque_tolerance [N m], torque_ticks.
    state = [I (n), p (n), then `layout.CURRENT_STATE`] (I only where some joint is sensed,
    p only where some is sensorless); estimate, speed: the current estimate and motor speed
    the update last saw; command: the i_cmd the law last held; the rest: what the sensor
    checks compare the next tick with.
    out: `layout.current`. The phase and encoder inputs are read only when any_sensed. Fault
    1, 2, 4, 5, 6, 7: the bridge is open (latched); fault 3: the phase sensing is
    implausible and the joint runs sensorless on the estimate."""
    n = p.shape[1]
    prediction, safety = _state_starts(n, any_sensed, all_sensed)
    for i in range(n):
        desired = command[VELOCITY.current_desired * n + i]
        i_cmd = _clip(desired, -p[P.current_limit, i], p[P.current_limit, i])
        omega = sensed[SENSED.motor_velocity * n + i]
        i_hat = 0.0 if all_sensed else state[prediction + i]
        fault = state[safety + S.fault * n + i]
        finite = math.isfinite(desired) and math.isfinite(omega)
        error, feedback, measured, magnitude, d_current = 0.0, 0.0, 0.0, 0.0, 0.0
        if any_sensed:
            error, measured, magnitude, d_current, ok = _measured_current(
                p[P.sensed, i], i_cmd, i_hat, fault, phase_a[i], phase_b[i],
                encoder[ENCODER.electrical_angle * n + i], state[safety + S.estimate * n + i])
            finite = finite and ok
            i_hat = measured
            feedback = 0.0 if fault == 3.0 else p[P.kp, i] * error + p[P.ki, i] * state[i]
        v = (p[P.feedforward_gain, i] * (i_cmd - p[P.decay, i] * i_hat)
             + p[P.back_emf_feedforward, i] * omega + feedback)
        bus = p[P.bus_voltage, i]
        out[B.voltage_saturated * n + i] = 1.0 if abs(v) > bus else 0.0
        v = _clip(v, -bus, bus)
        out[B.voltage * n + i] = v
        out[B.error * n + i] = error
        out[B.predicted * n + i] = 0.0 if all_sensed else _winding_step(p, i, i_hat, v, omega)
        over = state[safety + S.over_ticks * n + i] + 1.0 \
            if p[P.sensed, i] != 0.0 and magnitude > p[P.trip_current, i] else 0.0
        code, ticks, r_motor, r_link, theta, position = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        torque_residual, torque_ticks = 0.0, 0.0
        if any_sensed and p[P.sensor_check, i] != 0.0:
            code, ticks, r_motor, r_link, theta, position, ok = _sensor_check(
                p, sensed, encoder, state, safety, n, i, series_elastic)
            finite = finite and ok
            if ok and series_elastic and p[P.spring_stiffness, i] != 0.0:
                torque_residual, torque_ticks = _torque_check(p, sensed, state, safety, n, i,
                                                              measured)
        fault = _latched_fault(fault, finite, over >= p[P.trip_ticks, i],
                               code if ticks >= p[P.sensor_ticks, i] else 0.0,
                               torque_ticks >= p[P.torque_ticks, i])
        out[B.over_ticks * n + i] = over
        out[B.joint_fault * n + i] = fault
        out[B.measured * n + i] = measured
        out[B.motor_velocity * n + i] = omega
        out[B.d_current * n + i] = d_current
        out[B.sensor_ticks * n + i] = ticks
        out[B.motor_residual * n + i] = r_motor
        out[B.link_residual * n + i] = r_link
        out[B.motor_position * n + i] = theta
        out[B.link_position * n + i] = position
        out[B.bridge_open * n + i] = 0.0
        out[B.torque_residual * n + i] = torque_residual
        out[B.torque_ticks * n + i] = torque_ticks
        if fault != 0.0 and fault != 3.0:
            _open_bridge(out, state, n, i, prediction, all_sensed)


@JIT
def _measured_current(sensed, i_cmd, i_hat, fault, phase_a, phase_b, theta_e, estimate):
    """A joint's current as the law takes it, (error, measured, magnitude, d_current, all
    finite): from its phases (`sensed` 1.0); a sensorless joint's from the model (`i_hat`);
    with its phases no longer believed (fault 3) the drive's `estimate`, its magnitude still
    checked against the phases so that a real over-current trips."""
    measured = q_current_from_phases(phase_a, phase_b, theta_e)
    error, magnitude, d_current, finite = i_cmd - measured, 0.0, 0.0, True
    if sensed == 0.0:
        error, measured = 0.0, i_hat
        magnitude = abs(i_hat)
    elif fault == 3.0:  # the phases are not believed: the model's estimate, but a
        # current either sees over the trip level trips (a stuck bridge, say)
        phases = math.hypot(measured, d_current_from_phases(phase_a, phase_b, theta_e))
        error, measured = 0.0, estimate
        magnitude = abs(measured)
        if math.isfinite(phases) and phases > magnitude:
            magnitude = phases
    else:
        d_current = d_current_from_phases(phase_a, phase_b, theta_e)
        magnitude = math.sqrt(measured * measured + d_current * d_current)
        finite = math.isfinite(measured) and math.isfinite(d_current)
    return error, measured, magnitude, d_current, finite


@JIT
def _latched_fault(fault, finite, over_current, sensor_code, torque_implausible):
    """A joint's fault code after this tick: one that opened the bridge stays, but a joint
    running sensorless (3) can still trip into any other (in this order)."""
    if fault != 0.0 and fault != 3.0:
        return fault
    if not finite:
        return 2.0
    if over_current:
        return 1.0
    if sensor_code != 0.0:
        return sensor_code
    if torque_implausible:
        return 7.0
    return fault


@JIT
def _open_bridge(out, state, n, i, prediction, all_sensed):
    """Joint i's bundle with its bridge open: no voltage, the model's prediction held, and no
    NaN anywhere (a C++ gain picking the voltage out of the bundle would spread one, 0 x NaN,
    to every joint)."""
    out[B.voltage * n + i] = 0.0
    out[B.voltage_saturated * n + i] = 0.0
    out[B.error * n + i] = 0.0
    if not all_sensed:
        out[B.predicted * n + i] = state[prediction + i]
    for field in (B.measured, B.motor_velocity, B.d_current, B.sensor_ticks,
                  B.motor_residual, B.link_residual, B.motor_position,
                  B.link_position, B.torque_residual, B.torque_ticks):
        out[field * n + i] = 0.0
    out[B.bridge_open * n + i] = 1.0


@JIT
def _state_starts(n, any_sensed, all_sensed):
    """Where the prediction p and the `layout.CURRENT_STATE` part start: after the
    integral I (n, where any joint is sensed) and p (n, where any is sensorless)."""
    prediction = n if any_sensed else 0
    return prediction, prediction + (0 if all_sensed else n)


@JIT
def _torque_check(p, sensed, state, safety, n, i, current):
    """Joint i's spring torque k_s x deflection against the torque its measured q-axis
    `current` implies at the spring (the motor's equation, joint side: N (k_t i - F_c
    tanh(w / w_s) - b w - J_m dw/dt), dw the motor speed's change since the last tick),
    low-passed (torque_decay per tick): (the filtered residual [N m], ticks over
    torque_tolerance)."""
    omega = sensed[SENSED.motor_velocity * n + i]
    deflection = sensed[SENSED.spring_deflection * n + i]
    change = omega - state[safety + S.speed * n + i] \
        if state[safety + S.primed * n + i] != 0.0 else 0.0
    implied = (p[P.motor_torque, i] * current
               - p[P.coulomb, i] * math.tanh(omega * p[P.inverse_smoothing, i])
               - p[P.viscous, i] * omega - p[P.inertia_rate, i] * change)
    residual = p[P.spring_stiffness, i] * deflection - implied
    decay = p[P.torque_decay, i]
    filtered = decay * state[safety + S.torque_residual * n + i] + (1.0 - decay) * residual
    ticks = state[safety + S.torque_ticks * n + i] + 1.0 \
        if abs(filtered) > p[P.torque_tolerance, i] else 0.0
    return filtered, ticks


@JIT
def _sensor_check(p, sensed, encoder, state, safety, n, i, series_elastic):
    """The redundant position sensors of joint i against each other: (fault code or 0, ticks
    implausible, motor residual, link residual, encoder motor position, link position, all
    finite). The motor encoder against the integrated motor speed (code 4), against the link
    position plus the spring deflection (code 5), the link position against the integrated
    link speed (code 6); the residuals of the integrals leak by `leak` per tick."""
    omega = sensed[SENSED.motor_velocity * n + i]
    position, velocity = sensed[SENSED.position * n + i], sensed[SENSED.velocity * n + i]
    deflection = sensed[SENSED.spring_deflection * n + i] if series_elastic else 0.0
    theta, period, leak = encoder[ENCODER.motor_position * n + i], p[P.period, i], p[P.leak, i]
    ok = (math.isfinite(theta) and math.isfinite(position) and math.isfinite(velocity)
          and math.isfinite(deflection))
    if not ok:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    r_motor, r_link = 0.0, 0.0
    if state[safety + S.primed * n + i] != 0.0:  # last tick's positions are known
        r_motor = leak * state[safety + S.motor_residual * n + i] + period * omega - (
            theta - state[safety + S.motor_position * n + i])
        r_link = leak * state[safety + S.link_residual * n + i] + period * velocity - (
            position - state[safety + S.link_position * n + i])
    code = 0.0
    if abs(r_motor) > p[P.speed_tolerance, i]:
        code = 4.0
    elif abs(theta / p[P.gear_ratio, i] - position - deflection) > p[P.position_tolerance, i]:
        code = 5.0
    elif abs(r_link) > p[P.position_tolerance, i]:
        code = 6.0
    ticks = state[safety + S.sensor_ticks * n + i] + 1.0 if code != 0.0 else 0.0
    return code, ticks, r_motor, r_link, theta, position, True


@JIT
def current_update(p, bundle, applied, check, any_sensed, all_sensed, period, state):
    """`check`: compare each sensed joint's measured current vector (q and d) with the
    winding model's prediction (q only) from the last estimate and the applied voltage
    (`applied`); the estimate is then an observer: the prediction corrected by observer_gain
    x the q error until the phases are no longer believed (so a fault that grows over the
    tolerance is mostly not taken in when the joint goes sensorless). Sensorless (fault 3)
    the state holds the model stepped over the tick's own voltage: the current at the next
    tick, which that tick's law reads. Unchecked, the estimate is the measurement."""
    n = p.shape[1]
    prediction, safety = _state_starts(n, any_sensed, all_sensed)
    for i in range(n):
        fault = bundle[B.joint_fault * n + i]
        is_open = fault != 0.0 and fault != 3.0
        measured = bundle[B.measured * n + i]
        speed = bundle[B.motor_velocity * n + i]
        if any_sensed and not is_open and p[P.sensed, i] != 0.0 and fault != 3.0:
            # the error the last tick's held voltage left: its command against this current
            v = bundle[B.voltage * n + i]
            residual = state[safety + S.command * n + i] - measured
            winding = bundle[B.voltage_saturated * n + i] != 0.0 and residual * v > 0.0
            state[i] = state[i] + (0.0 if winding else period * residual)
            # this tick's command
            state[safety + S.command * n + i] = bundle[B.error * n + i] + measured
        if not all_sensed:
            state[prediction + i] = bundle[B.predicted * n + i]
        state[safety + S.over_ticks * n + i] = bundle[B.over_ticks * n + i]
        estimate, implausible = measured, 0.0
        if check and p[P.sensed, i] != 0.0 and not is_open:
            if fault != 3.0:  # the phases are still believed: check them
                predicted = _winding_step(p, i, state[safety + S.estimate * n + i],
                                          applied[i], state[safety + S.speed * n + i])
                q_error, d_error = measured - predicted, bundle[B.d_current * n + i]
                estimate = predicted
                if (math.sqrt(q_error * q_error + d_error * d_error)
                        > p[P.plausibility_tolerance, i]):
                    implausible = state[safety + S.implausible_ticks * n + i] + 1.0
                if implausible >= p[P.plausibility_ticks, i]:
                    fault = 3.0
                else:  # the observer leans toward the measurement
                    estimate = predicted + p[P.observer_gain, i] * q_error
            if fault == 3.0:  # sensorless from the next tick: it reads the winding model
                # stepped over this tick's commanded voltage, the current it will hold then
                # (a bridge that does not apply it is left to the phase-magnitude trip)
                estimate = _winding_step(p, i, estimate, bundle[B.voltage * n + i], speed)
        state[safety + S.fault * n + i] = fault
        if is_open:  # the bridge is open: nothing more to estimate
            continue
        state[safety + S.estimate * n + i] = estimate
        state[safety + S.speed * n + i] = speed
        state[safety + S.implausible_ticks * n + i] = implausible
        if any_sensed and p[P.sensor_check, i] != 0.0:
            for field, source in ((S.sensor_ticks, B.sensor_ticks),
                                  (S.motor_residual, B.motor_residual),
                                  (S.link_residual, B.link_residual),
                                  (S.motor_position, B.motor_position),
                                  (S.link_position, B.link_position),
                                  (S.torque_residual, B.torque_residual),
                                  (S.torque_ticks, B.torque_ticks)):
                state[safety + field * n + i] = bundle[source * n + i]
            state[safety + S.primed * n + i] = 1.0


layout.recompile_if_stale(globals(), JIT(lambda: layout.FINGERPRINT))

