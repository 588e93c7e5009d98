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

Runs at every 5 kHz tick, so the common cases take short paths with the same arithmetic:
an unchanged crumb leaves the state as it is (`next_state` None), and while the crumb is
younger than every joint's max_extrapolation nothing is held (dt = t - t_crumb for all).
"""

import numpy as np


def initial_state(n: int) -> np.ndarray:
    return np.zeros(3 * n + 2)


def _constant(value: np.ndarray) -> np.ndarray:
    value.flags.writeable = False
    return value


class Breadcrumbs:
    """The extrapolation of n joints; the state lives in the owning system's context."""

    def __init__(self, max_extrapolation: np.ndarray):
        n = max_extrapolation.size
        self._n = n
        self._max_extrapolation = max_extrapolation  # s, per joint
        self._youngest_hold = float(max_extrapolation.min())  # s: below this none is held
        self._zeros = _constant(np.zeros(n))
        self._not_stale = _constant(np.zeros(n, dtype=bool))

    def reference(self, state, crumb, t):
        """(q_ref, v_ref, a_ref, stale, next_state) at time t for the input crumb
        [q_cmd, v_cmd]; next_state is None when the state does not change. The arrays may
        be views of `state` and `crumb`: use them before either changes."""
        n = self._n
        primed = state[3 * n + 1]
        if not primed:  # the first crumb
            q_c, v_c, a_c, t_c = crumb[:n], crumb[n:], self._zeros, t
            next_state = np.concatenate((crumb, a_c, (t, 1.0)))
        elif (crumb == state[:2 * n]).all():
            q_c, v_c, a_c, t_c = state[:n], state[n:2 * n], state[2 * n:3 * n], state[3 * n]
            next_state = None if primed == 1.0 else np.concatenate((state[:3 * n], (t_c, 1.0)))
        else:  # a new crumb
            q_c, v_c, t_c = crumb[:n], crumb[n:], state[3 * n]
            a_c = (v_c - state[n:2 * n]) / (t - t_c) if t > t_c else self._zeros
            t_c = t
            next_state = np.concatenate((crumb, a_c, (t, 1.0)))
        elapsed = t - t_c
        if elapsed <= self._youngest_hold:
            q_ref = q_c + v_c * elapsed + 0.5 * a_c * elapsed * elapsed
            return q_ref, v_c + a_c * elapsed, a_c, self._not_stale, next_state
        dt = np.minimum(elapsed, self._max_extrapolation)
        moving = (v_c != 0.0) | (a_c != 0.0)
        stale = (elapsed > self._max_extrapolation) & moving
        q_ref = q_c + v_c * dt + 0.5 * a_c * dt * dt
        v_ref = np.where(stale, 0.0, v_c + a_c * dt)
        a_ref = np.where(stale, 0.0, a_c)
        return q_ref, v_ref, a_ref, stale, next_state
