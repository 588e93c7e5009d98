"""The drivers' sensor arithmetic at every 5 kHz tick, compiled (numba), in the same
operation order as the numpy it replaced (bit-identical results; see
`r2_drake/multiloop/kernels/`)."""

import numba
import numpy as np

from r2_drake import layout
from r2_drake.layout import ENCODER, PHASE_CURRENTS
from r2_drake.layout import ENCODER_PARAMS as P

_JIT = numba.njit(cache=True, nogil=True)
_TWO_PI_OVER_3 = 2.0 * np.pi / 3.0


@_JIT
def phase_currents_from_q(i_q, theta_e):
    """`multiloop.phase_currents.phase_currents_from_q` on floats, i_d = 0 (compiled here:
    numba's cache cannot follow a call into another file)."""
    i_a = 0.0 * np.cos(theta_e) - i_q * np.sin(theta_e)
    i_b = 0.0 * np.cos(theta_e - _TWO_PI_OVER_3) - i_q * np.sin(theta_e - _TWO_PI_OVER_3)
    return i_a, i_b


@_JIT
def encoder_counts(p, state, q_index, quantised, out):
    """MotorEncoder. p rows (`layout.ENCODER_PARAMS`): gear_ratio, counts_per_rad,
    rad_per_count, electrical_per_count (pole pairs * rad per count). out: `layout.encoder`
    = [motor_position, electrical_angle, counts]."""
    n = q_index.size
    for i in range(n):
        counts = p[P.gear_ratio, i] * state[q_index[i]] * p[P.counts_per_rad, i]
        if quantised:
            counts = np.floor(counts)
        out[ENCODER.motor_position * n + i] = counts * p[P.rad_per_count, i]
        out[ENCODER.electrical_angle * n + i] = p[P.electrical_per_count, i] * counts
        out[ENCODER.counts * n + i] = counts


@_JIT
def _quantise(value, resolution):
    return value if resolution == 0.0 else np.rint(value / resolution) * resolution


@_JIT
def phase_currents(electrical_per_joint, state, q_index, motor_current, actuator, noise,
                   resolution, out):
    """PhaseCurrentSensor: out = [phase_current_a, phase_current_b] (`layout.phase_currents`)
    of the true q-axis currents, plus noise (in the same layout), quantised."""
    n = q_index.size
    for i in range(n):
        i_a, i_b = phase_currents_from_q(motor_current[actuator[i]],
                                         electrical_per_joint[i] * state[q_index[i]])
        a, b = PHASE_CURRENTS.phase_current_a * n + i, PHASE_CURRENTS.phase_current_b * n + i
        out[a] = _quantise(i_a + noise[a], resolution)
        out[b] = _quantise(i_b + noise[b], resolution)


layout.recompile_if_stale(globals(), _JIT(lambda: layout.FINGERPRINT))
