"""Between-update references from RoboDyn's 50 Hz breadcrumbs (a helper of the outer loops).

RoboDyn sends (q_cmd, v_cmd) per joint at 50 Hz; the 5 kHz ImpedanceLoop and PositionLoop
must not step their reference every 20 ms. A breadcrumb is taken as new at the first tick at
which any joint's (q_cmd, v_cmd) differs from the stored one (RoboDyn's phase is unknown to
the driver). From then on the reference is the second-order extrapolation

    dt    = min(t - t_crumb, max_extrapolation)
    a     = (v_cmd - v_cmd_previous) / (t_crumb - t_crumb_previous)   (0 before two crumbs)
    q_ref = q_cmd + v_cmd dt + a dt^2 / 2,   v_ref = v_cmd + a dt,   a_ref = a

which is exact for a constant-acceleration segment, adds no delay (unlike interpolating
between the last two crumbs, which lags one RoboDyn period), and is continuous at the next
crumb when RoboDyn's own trajectory is smooth. Past max_extrapolation the reference is held
with zero velocity and acceleration (a stalled RoboDyn must not drive a joint away), which
is reported as `stale` for the joints it changes.

State layout (one discrete-state group of size 3 n + 2):
[q_cmd (n), v_cmd (n), a (n), t_crumb, primed].
"""

import numpy as np


def initial_state(n: int) -> np.ndarray:
    return np.zeros(3 * n + 2)


def reference(state, crumb, t, max_extrapolation):
    """(q_ref, v_ref, a_ref, stale, next_state) at time t for the input crumb [q_cmd, v_cmd]."""
    n = crumb.size // 2
    q_in, v_in = crumb[:n], crumb[n:]
    q_c, v_c, a_c = state[:n], state[n:2 * n], state[2 * n:3 * n]
    t_c, primed = state[3 * n], state[3 * n + 1]
    if not primed:
        q_c, v_c, a_c, t_c = q_in, v_in, np.zeros(n), t
    elif not (np.array_equal(q_in, q_c) and np.array_equal(v_in, v_c)):
        a_c = (v_in - v_c) / (t - t_c) if t > t_c else np.zeros(n)
        q_c, v_c, t_c = q_in, v_in, t
    elapsed = t - t_c
    dt = np.minimum(elapsed, max_extrapolation)
    moving = (v_c != 0.0) | (a_c != 0.0)
    stale = (elapsed > max_extrapolation) & moving
    q_ref = q_c + v_c * dt + 0.5 * a_c * dt * dt
    v_ref = np.where(stale, 0.0, v_c + a_c * dt)
    a_ref = np.where(stale, 0.0, a_c)
    next_state = np.concatenate((q_c, v_c, a_c, (t_c, 1.0)))
    return q_ref, v_ref, a_ref, stale, next_state
