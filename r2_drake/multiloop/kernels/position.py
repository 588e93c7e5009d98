"""The PositionLoop's law and update (joints without springs), compiled; the reference comes
from `breadcrumb.breadcrumb_reference` (called before the law, into its scratch)."""

from r2_drake import layout
from r2_drake.layout import CRUMBS_PER_JOINT, CRUMBS_SHARED, POSITION, SENSED
from r2_drake.layout import POSITION_PARAMS as P
from r2_drake.layout import POSITION_STATE as S
from r2_drake.layout import REFERENCE as R
from r2_drake.multiloop.kernels import JIT


@JIT
def position_law(p, sensed, state, any_ki, scratch, out):
    """PositionLoop. p rows (`layout.POSITION_PARAMS`): max_extrapolation, kp, ki,
    velocity_feedforward (1/0), gear_ratio, acceleration_feedforward (gear, or 0).
    state = [crumbs (`layout.crumbs_size`), `layout.POSITION_STATE`]; scratch: this tick's
    `breadcrumb.breadcrumb_reference` (`layout.reference`); out: `layout.position`."""
    n = p.shape[1]
    crumbs = CRUMBS_PER_JOINT * n + CRUMBS_SHARED
    for i in range(n):
        error = scratch[R.position_reference * n + i] - sensed[SENSED.position * n + i]
        rate = (p[P.velocity_feedforward, i] * scratch[R.velocity_reference * n + i]
                + p[P.kp, i] * error)
        if any_ki:
            rate = rate + p[P.ki, i] * state[crumbs + S.integral * n + i]
        out[POSITION.motor_velocity_desired * n + i] = p[P.gear_ratio, i] * rate
        out[POSITION.motor_acceleration_desired * n + i] = \
            p[P.acceleration_feedforward, i] * scratch[R.acceleration_reference * n + i]
        out[POSITION.command_stale * n + i] = scratch[R.stale * n + i]
        out[POSITION.error * n + i] = error
    for i in range(crumbs + 1):  # the next breadcrumbs and whether they changed
        out[POSITION.crumbs_next * n + i] = scratch[len(R) * n + i]


@JIT
def position_update(bundle, period, state):
    n = (state.size - CRUMBS_SHARED) // (CRUMBS_PER_JOINT + len(S))
    crumbs = CRUMBS_PER_JOINT * n + CRUMBS_SHARED
    if bundle[POSITION.crumbs_next * n + crumbs] != 0.0:  # crumbs_changed
        for i in range(crumbs):
            state[i] = bundle[POSITION.crumbs_next * n + i]
    for i in range(n):
        integral = crumbs + S.integral * n + i
        state[integral] = state[integral] + period * bundle[POSITION.error * n + i]


layout.recompile_if_stale(globals(), JIT(lambda: layout.FINGERPRINT))
