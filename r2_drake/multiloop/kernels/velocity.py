"""The motor VelocityLoop's reference (speed limit, virtual hardstops), law and update,
compiled."""

import math

from r2_drake.multiloop.kernels import JIT


def _clip(value, low, high):
    """np.clip's result for finite bounds low <= high (a copy per module: see `kernels`)."""
    return low if value < low else (high if value > high else value)


_clip = JIT(_clip)


@JIT
def velocity_reference(p, command, motor_position, out):
    """VelocityLoop, first half: w_cmd into out[2n:3n] (scratch), w_ref into out[3n:4n].
    p rows: 0 speed limit, 1 gear, 2 2 a_hs, 3 upper, 4 lower."""
    n = p.shape[1]
    for i in range(n):
        w_cmd = _clip(command[i], -p[0, i], p[0, i])
        q_m = motor_position[i] / p[1, i]
        w_up = p[1, i] * math.sqrt(p[2, i] * max(p[3, i] - q_m, 0.0))
        w_lo = -p[1, i] * math.sqrt(p[2, i] * max(q_m - p[4, i], 0.0))
        out[2 * n + i] = w_cmd
        out[3 * n + i] = _clip(w_cmd, w_lo, w_up)


@JIT
def velocity_law(p, command, sensed, state, tanh_ref, out):
    """VelocityLoop, second half, after `velocity_reference` and numpy's
    tanh(w_ref / w_s). p rows (after the reference's): 5 kp, 6 ki, 7 F_c, 8 b, 9 J,
    10 1 / k_t. state = [I]; out: `layout.velocity`."""
    n = p.shape[1]
    for i in range(n):
        desired, w_cmd, w_ref = command[i], out[2 * n + i], out[3 * n + i]
        alpha = 0.0 if w_ref != desired else command[n + i]
        error = w_ref - sensed[i]
        torque = (p[5, i] * error + p[6, i] * state[i] + p[7, i] * tanh_ref[i]
                  + p[8, i] * w_ref + p[9, i] * alpha)
        out[i] = torque * p[10, i]
        out[n + i] = 1.0 if w_cmd != desired else 0.0
        out[2 * n + i] = 1.0 if w_ref != w_cmd else 0.0
        out[3 * n + i] = error


@JIT
def velocity_update(bundle, current_limit, period, state):
    n = state.size
    for i in range(n):
        current, error = bundle[i], bundle[3 * n + i]
        winding = abs(current) > current_limit[i] and error * current > 0.0
        state[i] = state[i] + (0.0 if winding else period * error)
