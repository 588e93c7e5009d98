"""The outer loops' breadcrumb reference (ImpedanceLoop, PositionLoop), compiled."""

import math

from r2_drake import layout
from r2_drake.layout import CRUMB_CLOCK as K
from r2_drake.layout import CRUMBS as C
from r2_drake.layout import DESIRED_STATE as D
from r2_drake.layout import REFERENCE as R
from r2_drake.multiloop.kernels import JIT


@JIT
def _finite_crumb(crumb, n, i):
    return (math.isfinite(crumb[D.position_command * n + i])
            and math.isfinite(crumb[D.velocity_command * n + i]))


@JIT
def breadcrumb_reference(state, crumb, t, max_extrapolation, deceleration, out, at):
    """The outer loops' reference at time t for the input crumb (`layout.DESIRED_STATE`),
    written to out[at:] (`layout.reference`): q_ref, v_ref, a_ref, stale (n each), the next
    state (`layout.crumbs_size`) and 1.0 if the state changes.

    RoboDyn sends (q_cmd, v_cmd) per joint at 50 Hz; the 5 kHz ImpedanceLoop and PositionLoop
    must not step their reference every 20 ms. A breadcrumb is taken as new at the first tick at
    which any joint's (q_cmd, v_cmd) differs from the stored one (RoboDyn's phase is unknown to
    the driver); each joint also keeps the time its own crumb last changed, t_j. From then on
    the reference is the second-order extrapolation

        dt    = min(t - t_j, max_extrapolation)
        a     = (v_cmd - v_cmd_previous) / (t_crumb - t_crumb_previous)   (0 before two crumbs,
                                                                           and 0 if v_cmd = 0)
        q_ref = q_cmd + v_cmd dt + a dt^2 / 2,   v_ref = v_cmd + a dt,   a_ref = a

    which is exact for a constant-acceleration segment, adds no delay (unlike interpolating
    between the last two crumbs, which lags one RoboDyn period), and is continuous at the next
    crumb when RoboDyn's own trajectory is smooth (a moving joint's crumb changes with every
    crumb, so t_j is t_crumb). A crumb with v_cmd exactly 0 is RoboDyn holding (a move's end):
    extrapolating the last segment's deceleration from it would pull the reference past the
    target and, once past max_extrapolation, brake it there flagged stale; so it is held where
    it is (a mid-move reversal lands on exactly 0.0 only by chance). A joint's crumb with a
    non-finite value (a corrupted packet) is taken as no new crumb for that joint.

    The drive's command watchdog (as a real drive: lost packets extrapolated, then a stop):
    a joint whose crumb moves (v_cmd or a not 0) but has not changed for longer than
    max_extrapolation (the link's period plus a margin: a stalled RoboDyn, or its command
    link lost while the others' still arrive) is known to have lost its link. From then on
    (s = age - max_extrapolation) its reference brakes, from the extrapolation's (q_L, v_L)
    at the loss, to rest at the joint's `deceleration` D, and stays there (it must not drive
    away); this is reported as `stale`:

        q_ref = q_L + v_L s - sign(v_L) D s^2 / 2,  v_ref = v_L - sign(v_L) D s,
        a_ref = -sign(v_L) D                      while s < |v_L| / D; then at rest

    continuous in position and velocity at the loss (no step to zero velocity).

    State layout (`layout.CRUMBS`, `layout.CRUMB_CLOCK`, one discrete-state group of size
    `layout.crumbs_size`): [q_cmd (n), v_cmd (n), a (n), t_crumb, primed, t_j (n)].

    Runs at every 5 kHz tick: an unchanged crumb leaves the state as it is (the changed flag
    0).
    """
    n = crumb.size // len(D)
    clock, stamps = _offsets(n)[3:]
    nxt = at + len(R) * n
    primed = state[clock + K.primed]
    if not primed:  # the first crumb
        _take_first_crumb(crumb, t, out, nxt, n)
        changed = 1.0
    elif _crumb_unchanged(state, crumb, n):
        _keep_crumb(state, out, nxt, n)
        changed = 0.0 if primed == 1.0 else 1.0
    else:
        _take_new_crumb(state, crumb, t, out, nxt, n)
        changed = 1.0
    out[nxt + stamps + n] = changed
    _write_reference(out, t, max_extrapolation, deceleration, n, at, nxt)


@JIT
def _offsets(n):
    """Where the parts of the breadcrumb state of n joints start: q_cmd, v_cmd, a, the clock
    (t_crumb, primed), each joint's t_j; one place, so the helpers cannot disagree."""
    clock = len(C) * n  # t_crumb and primed, then each joint's t_j
    return C.position_command * n, C.velocity_command * n, C.acceleration * n, clock, \
        clock + len(K)


@JIT
def _crumb_unchanged(state, crumb, n):
    """No joint's finite (q_cmd, v_cmd) differs from the stored crumb: RoboDyn's phase is
    unknown to the driver, so any change is a new crumb."""
    q_at, v_at = _offsets(n)[:2]
    for i in range(n):  # a corrupted (non-finite) crumb is no crumb: the last one stays
        q_cmd, v_cmd = crumb[D.position_command * n + i], crumb[D.velocity_command * n + i]
        if _finite_crumb(crumb, n, i) and (q_cmd != state[q_at + i] or v_cmd != state[v_at + i]):
            return False
    return True


@JIT
def _take_first_crumb(crumb, t, out, nxt, n):
    """The next state from the first crumb alone: no previous one to take an acceleration
    from, every joint's crumb new at t."""
    q_at, v_at, a_at, clock, stamps = _offsets(n)
    for i in range(n):
        out[nxt + q_at + i] = crumb[D.position_command * n + i]
        out[nxt + v_at + i] = crumb[D.velocity_command * n + i]
        out[nxt + a_at + i] = 0.0
        out[nxt + stamps + i] = t
    out[nxt + clock + K.time] = t
    out[nxt + clock + K.primed] = 1.0


@JIT
def _keep_crumb(state, out, nxt, n):
    """The next state is the stored one: an unchanged crumb keeps its time, so the
    extrapolation runs on from it."""
    clock, stamps = _offsets(n)[3:]
    for i in range(stamps + n):
        out[nxt + i] = state[i]
    out[nxt + clock + K.primed] = 1.0


@JIT
def _take_new_crumb(state, crumb, t, out, nxt, n):
    """The next state from a new crumb: each joint's acceleration from its last two crumbs
    (0 for a hold), its t_j moved only where its own crumb changed; a non-finite joint keeps
    its last crumb."""
    q_at, v_at, a_at, clock, stamps = _offsets(n)
    t_c = state[clock + K.time]
    for i in range(n):  # a crumb at rest (v_cmd exactly 0) is a hold: no acceleration
        if not _finite_crumb(crumb, n, i):
            for field in (q_at, v_at, a_at):
                out[nxt + field + i] = state[field + i]
            out[nxt + stamps + i] = state[stamps + i]
            continue
        q_cmd, v_cmd = crumb[D.position_command * n + i], crumb[D.velocity_command * n + i]
        out[nxt + q_at + i], out[nxt + v_at + i] = q_cmd, v_cmd
        out[nxt + a_at + i] = (v_cmd - state[v_at + i]) / (t - t_c) \
            if t > t_c and v_cmd != 0.0 else 0.0
        mine = q_cmd != state[q_at + i] or v_cmd != state[v_at + i]
        out[nxt + stamps + i] = t if mine else state[stamps + i]
    out[nxt + clock + K.time] = t
    out[nxt + clock + K.primed] = 1.0


@JIT
def _write_reference(out, t, max_extrapolation, deceleration, n, at, nxt):
    """q_ref, v_ref, a_ref and stale at t into out[at:], from the next state at out[nxt:]:
    the extrapolation, or past max_extrapolation on a moving crumb the watchdog's brake."""
    q_at, v_at, a_at, _, stamps = _offsets(n)
    for i in range(n):
        q_c, v_c, a_c = out[nxt + q_at + i], out[nxt + v_at + i], out[nxt + a_at + i]
        age = t - out[nxt + stamps + i]
        dt = min(age, max_extrapolation[i])
        is_stale = age > max_extrapolation[i] and (v_c != 0.0 or a_c != 0.0)
        q, v, a = q_c + v_c * dt + 0.5 * a_c * dt * dt, v_c + a_c * dt, a_c
        if is_stale:  # the link is lost: brake from the reference at the loss to rest
            q, v, a = _brake(q, v, age - max_extrapolation[i], deceleration[i])
        out[at + R.position_reference * n + i] = q
        out[at + R.velocity_reference * n + i] = v
        out[at + R.acceleration_reference * n + i] = a
        out[at + R.stale * n + i] = 1.0 if is_stale else 0.0


@JIT
def _brake(q_lost, v_lost, s, deceleration):
    """(q, v, a) s after the loss of a reference at (q_lost, v_lost) braking to rest at
    `deceleration`: continuous in position and velocity, then held where it stopped."""
    sign = 1.0 if v_lost > 0.0 else (-1.0 if v_lost < 0.0 else 0.0)
    stop = abs(v_lost) / deceleration
    if s >= stop:
        return q_lost + 0.5 * v_lost * stop, 0.0, 0.0
    return q_lost + v_lost * s - 0.5 * sign * deceleration * s * s, \
        v_lost - sign * deceleration * s, -sign * deceleration


layout.recompile_if_stale(globals(), JIT(lambda: layout.FINGERPRINT))
