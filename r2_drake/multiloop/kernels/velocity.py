"""The motor VelocityLoop's reference (speed limit, virtual hardstops), law and update,
compiled."""

import math

from r2_drake import layout
from r2_drake.layout import ENCODER, SENSED, VELOCITY, VELOCITY_COMMAND
from r2_drake.layout import VELOCITY_PARAMS as P
from r2_drake.multiloop.kernels import JIT


def _clip(value, low, high):
    """np.clip's result for finite bounds low <= high (a copy per module: see `kernels`)."""
    return low if value < low else (high if value > high else value)


_clip = JIT(_clip)


@JIT
def velocity_reference(p, command, encoder, out):
    """VelocityLoop, first half: w_cmd into out's hardstop_active and w_ref into its error
    (scratch until `velocity_law`). p rows (`layout.VELOCITY_PARAMS`): speed_limit,
    gear_ratio, twice_deceleration 2 a_hs, upper and lower (the hardstops' margins in)."""
    n = p.shape[1]
    for i in range(n):
        limit, gear = p[P.speed_limit, i], p[P.gear_ratio, i]
        w_cmd = _clip(command[VELOCITY_COMMAND.motor_velocity_desired * n + i], -limit, limit)
        q_m = encoder[ENCODER.motor_position * n + i] / gear
        w_up = gear * math.sqrt(p[P.twice_deceleration, i] * max(p[P.upper, i] - q_m, 0.0))
        w_lo = -gear * math.sqrt(p[P.twice_deceleration, i] * max(q_m - p[P.lower, i], 0.0))
        out[VELOCITY.hardstop_active * n + i] = w_cmd
        out[VELOCITY.error * n + i] = _clip(w_cmd, w_lo, w_up)


@JIT
def velocity_law(p, command, sensed, state, tanh_ref, out):
    """VelocityLoop, second half, after `velocity_reference` and numpy's
    tanh(w_ref / w_s). p rows (after the reference's): kp, ki, coulomb F_c, viscous b,
    inertia J, inverse_torque_constant 1 / k_t. state = [I]; out: `layout.velocity`."""
    n = p.shape[1]
    for i in range(n):
        desired = command[VELOCITY_COMMAND.motor_velocity_desired * n + i]
        w_cmd = out[VELOCITY.hardstop_active * n + i]
        w_ref = out[VELOCITY.error * n + i]
        alpha = 0.0 if w_ref != desired \
            else command[VELOCITY_COMMAND.motor_acceleration_desired * n + i]
        error = w_ref - sensed[SENSED.motor_velocity * n + i]
        torque = (p[P.kp, i] * error + p[P.ki, i] * state[i] + p[P.coulomb, i] * tanh_ref[i]
                  + p[P.viscous, i] * w_ref + p[P.inertia, i] * alpha)
        out[VELOCITY.current_desired * n + i] = torque * p[P.inverse_torque_constant, i]
        out[VELOCITY.velocity_limited * n + i] = 1.0 if w_cmd != desired else 0.0
        out[VELOCITY.hardstop_active * n + i] = 1.0 if w_ref != w_cmd else 0.0
        out[VELOCITY.error * n + i] = error


@JIT
def velocity_update(bundle, current_limit, period, state):
    n = state.size  # the integral alone
    for i in range(n):
        current = bundle[VELOCITY.current_desired * n + i]
        error = bundle[VELOCITY.error * n + i]
        winding = abs(current) > current_limit[i] and error * current > 0.0
        state[i] = state[i] + (0.0 if winding else period * error)


layout.recompile_if_stale(globals(), JIT(lambda: layout.FINGERPRINT))
