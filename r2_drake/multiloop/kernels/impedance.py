"""The ImpedanceLoop's law and update, compiled; the reference comes from
`breadcrumb.breadcrumb_reference` (called before the law, into its scratch)."""

import math

from r2_drake import layout
from r2_drake.layout import CRUMBS_PER_JOINT, CRUMBS_SHARED, DYNAMICS, IMPEDANCE, SENSED
from r2_drake.layout import IMPEDANCE_PARAMS as P
from r2_drake.layout import IMPEDANCE_STATE as S
from r2_drake.layout import REFERENCE as R
from r2_drake.multiloop.kernels import JIT


def _clip(value, low, high):
    """np.clip's result for finite bounds low <= high (a copy per module: see `kernels`)."""
    return low if value < low else (high if value > high else value)


_clip = JIT(_clip)


@JIT
def impedance_law(p, sensed, dynamics, state, any_integrator, ref, out):
    """ImpedanceLoop. p rows (`layout.IMPEDANCE_PARAMS`): max_extrapolation, ki (0 where
    disabled), smoothing alpha. state = [crumbs (`layout.crumbs_size`),
    `layout.IMPEDANCE_STATE` = I, tau[k-1] (n each), the last finite dynamics packet
    (`layout.DYNAMICS`)]; ref: this tick's `breadcrumb.breadcrumb_reference`
    (`layout.reference`); out: `layout.impedance`. A joint's dynamics with a non-finite
    field (a corrupted packet) is taken as no packet: the last finite one stays. Once the
    joint's link is lost (ref's stale), its torque feedforward (the lost trajectory's
    inertial torque) is dropped; the gravity torque stays. Returns False if a torque limit
    is negative."""
    n = p.shape[1]
    crumbs = CRUMBS_PER_JOINT * n + CRUMBS_SHARED
    held = crumbs + len(S) * n
    ok = True
    for i in range(n):
        src, at = (dynamics, i) if _finite_packet(dynamics, n, i) else (state, held + i)
        k, d = src[at + DYNAMICS.stiffness * n], src[at + DYNAMICS.damping * n]
        limit = src[at + DYNAMICS.torque_limit * n]
        stale = ref[R.stale * n + i]
        torque_ff = 0.0 if stale != 0.0 else src[at + DYNAMICS.torque_feedforward * n]
        if limit < 0.0:
            ok = False
        error = ref[R.position_reference * n + i] - sensed[SENSED.position * n + i]
        feedback = k * error + d * (ref[R.velocity_reference * n + i]
                                    - sensed[SENSED.velocity * n + i])
        if any_integrator:
            feedback = feedback + p[P.ki, i] * state[crumbs + S.integral * n + i]
        tau_fb = _clip(feedback, -limit, limit)
        raw = tau_fb + torque_ff + src[at + DYNAMICS.gravity_torque * n]
        previous = state[crumbs + S.previous_torque * n + i]
        out[IMPEDANCE.torque_desired * n + i] = previous + p[P.smoothing, i] * (raw - previous)
        out[IMPEDANCE.acceleration_desired * n + i] = ref[R.acceleration_reference * n + i]
        out[IMPEDANCE.feedback_torque * n + i] = tau_fb
        out[IMPEDANCE.feedback_saturated * n + i] = 1.0 if abs(feedback) > limit else 0.0
        out[IMPEDANCE.command_stale * n + i] = stale
        out[IMPEDANCE.error * n + i] = error
        out[IMPEDANCE.feedback * n + i] = feedback
    for i in range(crumbs + 1):  # the next breadcrumbs and whether they changed
        out[IMPEDANCE.crumbs_next * n + i] = ref[len(R) * n + i]
    return ok


@JIT
def _finite_packet(dynamics, n, i):
    """Joint i's dynamics fields are all finite."""
    for field in range(len(DYNAMICS)):
        if not math.isfinite(dynamics[field * n + i]):
            return False
    return True


@JIT
def impedance_update(p, bundle, dynamics, enabled, period, any_integrator, state):
    n = p.shape[1]
    crumbs = CRUMBS_PER_JOINT * n + CRUMBS_SHARED
    held = crumbs + len(S) * n
    for i in range(n):
        if _finite_packet(dynamics, n, i):
            for field in range(len(DYNAMICS)):
                state[held + field * n + i] = dynamics[field * n + i]
    if bundle[IMPEDANCE.crumbs_next * n + crumbs] != 0.0:  # crumbs_changed
        for i in range(crumbs):
            state[i] = bundle[IMPEDANCE.crumbs_next * n + i]
    for i in range(n):
        if any_integrator:
            error, feedback = bundle[IMPEDANCE.error * n + i], bundle[IMPEDANCE.feedback * n + i]
            winding = bundle[IMPEDANCE.feedback_saturated * n + i] != 0.0 \
                and error * feedback > 0.0
            integral = crumbs + S.integral * n + i
            state[integral] = state[integral] + (
                period * error if enabled[i] and not winding else 0.0)
        state[crumbs + S.previous_torque * n + i] = bundle[IMPEDANCE.torque_desired * n + i]


layout.recompile_if_stale(globals(), JIT(lambda: layout.FINGERPRINT))
