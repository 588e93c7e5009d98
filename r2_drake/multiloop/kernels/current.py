"""The CurrentLoop's law (with the drive's safety checks) and update, compiled."""

import math

import numpy as np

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
    return p[4, i] * current + p[5, i] * (voltage - p[7, i] * omega)


@JIT
def current_law(p, command, sensed, phase_a, phase_b, encoder, state, any_sensed, all_sensed,
                series_elastic, out):
    """CurrentLoop. p rows: 0 current limit, 1 kp, 2 ki, 3 sensed (1/0), 4 a, 5 (1-a)/R,
    6 R/(1-a) (0 without feedforward), 7 k_e, 8 k_e feedforward, 9 bus voltage, 10 trip
    current, 11 trip ticks, 12 plausibility tolerance [A], 13 plausibility ticks, 14 sensor
    check (1/0), 15 gear ratio, 16 speed tolerance [rad, motor], 17 position tolerance [rad,
    joint], 18 the residuals' leak per tick, 19 sensor ticks, 20 period [s], 21 the current
    observer's gain per tick (`current_update`); the torque check (`_torque_check`, 0 in row
    22: off): 22 k_s, 23 k_t N, 24 N F_c, 25 1 / w_s, 26 N b, 27 N J_m / T, 28 its filter's
    decay per tick, 29 its tolerance [N m], 30 its ticks.
    state = [I (n), p (n), over_ticks (n), fault (n), m (n), w (n), implausible (n),
    sensor_ticks (n), motor residual (n), link residual (n), motor position (n), link
    position (n), primed (n), torque residual (n), torque ticks (n), command (n)] (I only
    where some joint is sensed, p only where some is sensorless); m, w: the current estimate
    and motor speed the update last saw; command: the i_cmd the law last held; the rest: what
    the sensor checks compare the next tick with.
    out: `layout.current`. The phase and encoder inputs are read only when any_sensed. Fault
    1, 2, 4, 5, 6, 7: the bridge is open (latched); fault 3: the phase sensing is
    implausible and the joint runs sensorless on m."""
    n = p.shape[1]
    safety = n * ((1 if any_sensed else 0) + (0 if all_sensed else 1))
    for i in range(n):
        i_cmd = _clip(command[i], -p[0, i], p[0, i])
        omega = sensed[i]
        i_hat = 0.0 if all_sensed else state[(n if any_sensed else 0) + i]
        fault = state[safety + n + i]
        finite = math.isfinite(command[i]) and math.isfinite(omega)
        error, feedback, measured, magnitude, d_current = 0.0, 0.0, 0.0, 0.0, 0.0
        if any_sensed:
            theta_e = encoder[n + i]
            measured = q_current_from_phases(phase_a[i], phase_b[i], theta_e)
            error = i_cmd - measured
            if p[3, i] == 0.0:
                error, measured = 0.0, i_hat
                magnitude = abs(i_hat)
            elif fault == 3.0:  # the phases are not believed: the model's estimate, but a
                # current either sees over the trip level trips (a stuck bridge, say)
                phases = math.hypot(measured, d_current_from_phases(phase_a[i], phase_b[i],
                                                                    theta_e))
                error, measured = 0.0, state[safety + 2 * n + i]
                magnitude = abs(measured)
                if math.isfinite(phases) and phases > magnitude:
                    magnitude = phases
            else:
                d_current = d_current_from_phases(phase_a[i], phase_b[i], theta_e)
                magnitude = math.sqrt(measured * measured + d_current * d_current)
                finite = finite and math.isfinite(measured) and math.isfinite(d_current)
            i_hat = measured
            feedback = 0.0 if fault == 3.0 else p[1, i] * error + p[2, i] * state[i]
        v = p[6, i] * (i_cmd - p[4, i] * i_hat) + p[8, i] * omega + feedback
        out[n + i] = 1.0 if abs(v) > p[9, i] else 0.0
        v = _clip(v, -p[9, i], p[9, i])
        out[i] = v
        out[2 * n + i] = error
        out[3 * n + i] = 0.0 if all_sensed else _winding_step(p, i, i_hat, v, omega)
        over = state[safety + i] + 1.0 if p[3, i] != 0.0 and magnitude > p[10, i] else 0.0
        code, ticks, r_motor, r_link, theta, position = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        torque_residual, torque_ticks = 0.0, 0.0
        if any_sensed and p[14, i] != 0.0:
            code, ticks, r_motor, r_link, theta, position, ok = _sensor_check(
                p, sensed, encoder, state, safety, n, i, series_elastic)
            finite = finite and ok
            if ok and series_elastic and p[22, i] != 0.0:
                torque_residual, torque_ticks = _torque_check(p, sensed, state, safety, n, i,
                                                              measured)
        if fault == 0.0 or fault == 3.0:
            if not finite:
                fault = 2.0
            elif over >= p[11, i]:
                fault = 1.0
            elif code != 0.0 and ticks >= p[19, i]:
                fault = code
            elif torque_ticks >= p[30, i]:
                fault = 7.0
        out[4 * n + i] = over
        out[5 * n + i] = fault
        out[6 * n + i] = measured
        out[7 * n + i] = omega
        out[8 * n + i] = d_current
        out[9 * n + i] = ticks
        out[10 * n + i] = r_motor
        out[11 * n + i] = r_link
        out[12 * n + i] = theta
        out[13 * n + i] = position
        out[14 * n + i] = 0.0
        out[15 * n + i] = torque_residual
        out[16 * n + i] = torque_ticks
        if fault != 0.0 and fault != 3.0:  # open bridge: no voltage, integrator and model held
            out[i], out[n + i], out[2 * n + i] = 0.0, 0.0, 0.0
            if not all_sensed:
                out[3 * n + i] = state[(n if any_sensed else 0) + i]
            # No NaN anywhere in the bundle: a C++ gain picking the voltage out of it would
            # spread one (0 x NaN) to every joint.
            for field in range(6, 14):
                out[field * n + i] = 0.0
            out[14 * n + i] = 1.0
            out[15 * n + i], out[16 * n + i] = 0.0, 0.0


@JIT
def _torque_check(p, sensed, state, safety, n, i, current):
    """Joint i's spring torque k_s x deflection against the torque its measured q-axis
    `current` implies at the spring (the motor's equation, joint side: N (k_t i - F_c
    tanh(w / w_s) - b w - J_m dw/dt), dw the motor speed's change since the last tick),
    low-passed (p[28] per tick): (the filtered residual [N m], ticks over p[29])."""
    omega, deflection = sensed[i], sensed[3 * n + i]
    change = omega - state[safety + 3 * n + i] if state[safety + 10 * n + i] != 0.0 else 0.0
    implied = (p[23, i] * current - p[24, i] * math.tanh(omega * p[25, i]) - p[26, i] * omega
               - p[27, i] * change)
    residual = p[22, i] * deflection - implied
    filtered = p[28, i] * state[safety + 11 * n + i] + (1.0 - p[28, i]) * residual
    ticks = state[safety + 12 * n + i] + 1.0 if abs(filtered) > p[29, i] else 0.0
    return filtered, ticks


@JIT
def _sensor_check(p, sensed, encoder, state, safety, n, i, series_elastic):
    """The redundant position sensors of joint i against each other: (fault code or 0, ticks
    implausible, motor residual, link residual, encoder motor position, link position, all
    finite). The motor encoder against the integrated motor speed (code 4), against the link
    position plus the spring deflection (code 5), the link position against the integrated
    link speed (code 6); the residuals of the integrals leak by p[18] per tick."""
    omega, position, velocity = sensed[i], sensed[n + i], sensed[2 * n + i]
    deflection = sensed[3 * n + i] if series_elastic else 0.0
    theta, period, leak = encoder[i], p[20, i], p[18, i]
    ok = (math.isfinite(theta) and math.isfinite(position) and math.isfinite(velocity)
          and math.isfinite(deflection))
    if not ok:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    r_motor, r_link = 0.0, 0.0
    if state[safety + 10 * n + i] != 0.0:  # primed: last tick's positions are known
        r_motor = leak * state[safety + 6 * n + i] + period * omega - (
            theta - state[safety + 8 * n + i])
        r_link = leak * state[safety + 7 * n + i] + period * velocity - (
            position - state[safety + 9 * n + i])
    code = 0.0
    if abs(r_motor) > p[16, i]:
        code = 4.0
    elif abs(theta / p[15, i] - position - deflection) > p[17, i]:
        code = 5.0
    elif abs(r_link) > p[17, i]:
        code = 6.0
    ticks = state[safety + 5 * n + i] + 1.0 if code != 0.0 else 0.0
    return code, ticks, r_motor, r_link, theta, position, True


@JIT
def current_update(p, bundle, applied, check, any_sensed, all_sensed, period, state):
    """`check`: compare each sensed joint's measured current vector (q and d) with the
    winding model's prediction (q only) from the last estimate and the applied voltage
    (`applied`); the estimate is then an observer: the prediction corrected by p[21] x the
    q error until the phases are no longer believed (so a fault that grows over the
    tolerance is mostly not taken in when the joint goes sensorless). Sensorless (fault 3)
    the state holds the model stepped over the tick's own voltage: the current at the next
    tick, which that tick's law reads. Unchecked, the estimate is the measurement."""
    n = bundle.size // 17
    safety = n * ((1 if any_sensed else 0) + (0 if all_sensed else 1))
    for i in range(n):
        fault = bundle[5 * n + i]
        is_open = fault != 0.0 and fault != 3.0
        if any_sensed and not is_open and p[3, i] != 0.0 and fault != 3.0:
            # the error the last tick's held voltage left: its command against this current
            v, measured = bundle[i], bundle[6 * n + i]
            residual = state[safety + 13 * n + i] - measured
            winding = bundle[n + i] != 0.0 and residual * v > 0.0
            state[i] = state[i] + (0.0 if winding else period * residual)
            state[safety + 13 * n + i] = bundle[2 * n + i] + measured  # this tick's command
        if not all_sensed:
            state[(n if any_sensed else 0) + i] = bundle[3 * n + i]
        state[safety + i] = bundle[4 * n + i]
        estimate, implausible = bundle[6 * n + i], 0.0
        if check and p[3, i] != 0.0 and not is_open:
            if fault != 3.0:  # the phases are still believed: check them
                predicted = _winding_step(p, i, state[safety + 2 * n + i], applied[i],
                                          state[safety + 3 * n + i])
                q_error, d_error = bundle[6 * n + i] - predicted, bundle[8 * n + i]
                estimate = predicted
                if math.sqrt(q_error * q_error + d_error * d_error) > p[12, i]:
                    implausible = state[safety + 4 * n + i] + 1.0
                if implausible >= p[13, i]:
                    fault = 3.0
                else:  # the observer leans toward the measurement
                    estimate = predicted + p[21, i] * q_error
            if fault == 3.0:  # sensorless from the next tick: it reads the winding model
                # stepped over this tick's commanded voltage, the current it will hold then
                # (a bridge that does not apply it is left to the phase-magnitude trip)
                estimate = _winding_step(p, i, estimate, bundle[i], bundle[7 * n + i])
        state[safety + n + i] = fault
        if is_open:  # the bridge is open: nothing more to estimate
            continue
        state[safety + 2 * n + i] = estimate
        state[safety + 3 * n + i] = bundle[7 * n + i]
        state[safety + 4 * n + i] = implausible
        if any_sensed and p[14, i] != 0.0:
            for k in range(5):  # sensor ticks, the residuals, the positions
                state[safety + (5 + k) * n + i] = bundle[(9 + k) * n + i]
            state[safety + 10 * n + i] = 1.0
            state[safety + 11 * n + i] = bundle[15 * n + i]  # the torque check's residual
            state[safety + 12 * n + i] = bundle[16 * n + i]  # and ticks

