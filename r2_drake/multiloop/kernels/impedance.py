"""The ImpedanceLoop's law and update, compiled; the reference comes from
`breadcrumb.breadcrumb_reference` (called before the law, into its scratch)."""

import math

from r2_drake.multiloop.kernels import JIT


def _clip(value, low, high):
    """np.clip's result for finite bounds low <= high (a copy per module: see `kernels`)."""
    return low if value < low else (high if value > high else value)


_clip = JIT(_clip)


@JIT
def impedance_law(p, sensed, dynamics, state, any_integrator, ref, out):
    """ImpedanceLoop. p rows: 0 max_extrapolation, 1 k_i (0 where disabled), 2 alpha.
    state = [crumbs (4n+2), I (n), tau[k-1] (n), the last finite dynamics packet (5n)];
    ref: this tick's `breadcrumb.breadcrumb_reference` (8 n + 3 entries); out:
    `layout.impedance`. A joint's dynamics with a non-finite field (a corrupted packet) is
    taken as no packet: the last finite one stays. Once the joint's link is lost (ref's
    stale), its torque feedforward (the lost trajectory's inertial torque) is dropped; the
    gravity torque stays. Returns False if a torque limit is negative."""
    n = p.shape[1]
    crumbs = 4 * n + 2
    held = crumbs + 2 * n
    ok = True
    for i in range(n):
        src, at = (dynamics, i) if _finite_packet(dynamics, n, i) else (state, held + i)
        k, d, limit = src[at], src[at + n], src[at + 2 * n]
        torque_ff = 0.0 if ref[3 * n + i] != 0.0 else src[at + 3 * n]
        if limit < 0.0:
            ok = False
        error = ref[i] - sensed[n + i]
        feedback = k * error + d * (ref[n + i] - sensed[2 * n + i])
        if any_integrator:
            feedback = feedback + p[1, i] * state[crumbs + i]
        tau_fb = _clip(feedback, -limit, limit)
        raw = tau_fb + torque_ff + src[at + 4 * n]
        previous = state[crumbs + n + i]
        out[i] = previous + p[2, i] * (raw - previous)
        out[n + i] = ref[2 * n + i]
        out[2 * n + i] = tau_fb
        out[3 * n + i] = 1.0 if abs(feedback) > limit else 0.0
        out[4 * n + i] = ref[3 * n + i]
        out[5 * n + i] = error
        out[6 * n + i] = feedback
    for i in range(crumbs + 1):
        out[7 * n + i] = ref[4 * n + i]
    return ok


@JIT
def _finite_packet(dynamics, n, i):
    """Joint i's five dynamics fields are all finite."""
    for field in range(5):
        if not math.isfinite(dynamics[field * n + i]):
            return False
    return True


@JIT
def impedance_update(p, bundle, dynamics, enabled, period, any_integrator, state):
    n = p.shape[1]
    crumbs = 4 * n + 2
    held = crumbs + 2 * n
    for i in range(n):
        if _finite_packet(dynamics, n, i):
            for field in range(5):
                state[held + field * n + i] = dynamics[field * n + i]
    if bundle[7 * n + crumbs] != 0.0:
        for i in range(crumbs):
            state[i] = bundle[7 * n + i]
    for i in range(n):
        if any_integrator:
            error, feedback = bundle[5 * n + i], bundle[6 * n + i]
            winding = bundle[3 * n + i] != 0.0 and error * feedback > 0.0
            state[crumbs + i] = state[crumbs + i] + (
                period * error if enabled[i] and not winding else 0.0)
        state[crumbs + n + i] = bundle[i]
