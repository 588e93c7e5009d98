"""The drivers' sensor arithmetic at every 5 kHz tick, compiled (numba), in the same
operation order as the numpy it replaced (bit-identical results; see
`r2_drake/multiloop/kernels/`)."""

import numba
import numpy as np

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
    """MotorEncoder. p rows: 0 gear, 1 counts per rad, 2 rad per count, 3 pole pairs * rad
    per count. out: `layout.encoder` = [motor_position, electrical_angle, counts]."""
    n = q_index.size
    for i in range(n):
        counts = p[0, i] * state[q_index[i]] * p[1, i]
        if quantised:
            counts = np.floor(counts)
        out[i] = counts * p[2, i]
        out[n + i] = p[3, i] * counts
        out[2 * n + i] = counts


@_JIT
def _quantise(value, resolution):
    return value if resolution == 0.0 else np.rint(value / resolution) * resolution


@_JIT
def phase_currents(electrical_per_joint, state, q_index, motor_current, actuator, noise,
                   resolution, out):
    """PhaseCurrentSensor: out = [phase_current_a, phase_current_b] (`layout.phase_currents`)
    of the true q-axis currents, plus noise, quantised."""
    n = q_index.size
    for i in range(n):
        i_a, i_b = phase_currents_from_q(motor_current[actuator[i]],
                                         electrical_per_joint[i] * state[q_index[i]])
        out[i] = _quantise(i_a + noise[i], resolution)
        out[n + i] = _quantise(i_b + noise[n + i], resolution)
