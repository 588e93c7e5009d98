"""The PositionLoop's law and update (joints without springs), compiled; the reference comes
from `breadcrumb.breadcrumb_reference` (called before the law, into its scratch)."""

from r2_drake.multiloop.kernels import JIT


@JIT
def position_law(p, sensed, state, any_ki, scratch, out):
    """PositionLoop. p rows: 0 max_extrapolation, 1 kp, 2 ki, 3 velocity feedforward,
    4 gear, 5 gear * feedforward. state = [crumbs (4n+2), I (n)]; scratch: this tick's
    `breadcrumb.breadcrumb_reference` (8 n + 3 entries); out: `layout.position`."""
    n = p.shape[1]
    crumbs = 4 * n + 2
    for i in range(n):
        error = scratch[i] - sensed[n + i]
        rate = p[3, i] * scratch[n + i] + p[1, i] * error
        if any_ki:
            rate = rate + p[2, i] * state[crumbs + i]
        out[i] = p[4, i] * rate
        out[n + i] = p[5, i] * scratch[2 * n + i]
        out[2 * n + i] = scratch[3 * n + i]
        out[3 * n + i] = error
    for i in range(crumbs + 1):
        out[4 * n + i] = scratch[4 * n + i]


@JIT
def position_update(bundle, period, state):
    n = (state.size - 2) // 5
    crumbs = 4 * n + 2
    if bundle[4 * n + crumbs] != 0.0:
        for i in range(crumbs):
            state[i] = bundle[4 * n + i]
    for i in range(n):
        state[crumbs + i] = state[crumbs + i] + period * bundle[3 * n + i]
