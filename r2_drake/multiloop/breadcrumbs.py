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

Runs at every 5 kHz tick: an unchanged crumb leaves the state as it is (the changed flag
0), and while the crumb is younger than every joint's max_extrapolation (`youngest_hold`)
nothing is held (dt = t - t_crumb for all).
"""

import numba
import numpy as np


def initial_state(n: int) -> np.ndarray:
    return np.zeros(3 * n + 2)


@numba.njit(cache=True, nogil=True)
def breadcrumb_reference(state, crumb, t, max_extrapolation, youngest_hold, out, at):
    """The reference at time t for the input crumb [q_cmd, v_cmd], written to out[at:]:
    q_ref, v_ref, a_ref, stale (n each), the next state (3 n + 2) and 1.0 if the state
    changes (compiled: the outer loops call it from their kernels at every tick)."""
    n = crumb.size // 2
    q_ref, v_ref, a_ref, stale = at, at + n, at + 2 * n, at + 3 * n
    nxt = at + 4 * n
    changed = nxt + 3 * n + 2
    primed = state[3 * n + 1]
    same = True
    for i in range(2 * n):
        if crumb[i] != state[i]:
            same = False
            break
    if not primed:  # the first crumb
        for i in range(2 * n):
            out[nxt + i] = crumb[i]
        for i in range(n):
            out[nxt + 2 * n + i] = 0.0
        t_c = t
        out[nxt + 3 * n] = t
        out[nxt + 3 * n + 1] = 1.0
        out[changed] = 1.0
        base = nxt
    elif same:
        for i in range(3 * n):
            out[nxt + i] = state[i]
        t_c = state[3 * n]
        out[nxt + 3 * n] = t_c
        out[nxt + 3 * n + 1] = 1.0
        out[changed] = 0.0 if primed == 1.0 else 1.0
        base = nxt
    else:  # a new crumb
        t_c = state[3 * n]
        for i in range(2 * n):
            out[nxt + i] = crumb[i]
        for i in range(n):
            out[nxt + 2 * n + i] = (crumb[n + i] - state[n + i]) / (t - t_c) if t > t_c \
                else 0.0
        t_c = t
        out[nxt + 3 * n] = t
        out[nxt + 3 * n + 1] = 1.0
        out[changed] = 1.0
        base = nxt
    elapsed = t - t_c
    for i in range(n):
        q_c, v_c, a_c = out[base + i], out[base + n + i], out[base + 2 * n + i]
        if elapsed <= youngest_hold:
            out[q_ref + i] = q_c + v_c * elapsed + 0.5 * a_c * elapsed * elapsed
            out[v_ref + i] = v_c + a_c * elapsed
            out[a_ref + i] = a_c
            out[stale + i] = 0.0
        else:
            dt = min(elapsed, max_extrapolation[i])
            is_stale = elapsed > max_extrapolation[i] and (v_c != 0.0 or a_c != 0.0)
            out[q_ref + i] = q_c + v_c * dt + 0.5 * a_c * dt * dt
            out[v_ref + i] = 0.0 if is_stale else v_c + a_c * dt
            out[a_ref + i] = 0.0 if is_stale else a_c
            out[stale + i] = 1.0 if is_stale else 0.0
