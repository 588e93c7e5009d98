"""The one phase-current convention shared by the plant's current sensor and the CurrentLoop.

Amplitude-invariant Clarke/Park transform of a three-phase brushless motor, electrical angle
theta_e = pole_pairs * motor angle [rad]:

    i_a = i_d cos(theta_e)          - i_q sin(theta_e)
    i_b = i_d cos(theta_e - 2 pi/3) - i_q sin(theta_e - 2 pi/3)
    i_c = -(i_a + i_b)                                   (star point, no neutral current)

so a pure torque-producing current (i_d = 0) gives i_a = -i_q sin(theta_e). The bridge senses
two phases (a and b); the controller recovers i_q with Clarke (i_alpha = i_a,
i_beta = (i_a + 2 i_b)/sqrt(3)) then Park (i_q = -i_alpha sin(theta_e) + i_beta cos(theta_e)).
This is the convention's reference, elementwise on numpy arrays (one entry per joint) and on
floats; the compiled kernels carry their own scalar copies (`multiloop/kernels/current.py`,
`plant/kernels.py`: numba's cache cannot follow a call into another file), and
`tests/unit/test_multiloop_kernels.py` holds them to these bit for bit.
"""

import numpy as np

_TWO_PI_OVER_3 = 2.0 * np.pi / 3.0
_INV_SQRT3 = 1.0 / np.sqrt(3.0)


def phase_currents_from_q(i_q, theta_e, i_d=0.0):
    """Phase currents (i_a, i_b) [A] of a q-axis current i_q [A] (and d-axis i_d [A])."""
    i_a = i_d * np.cos(theta_e) - i_q * np.sin(theta_e)
    i_b = i_d * np.cos(theta_e - _TWO_PI_OVER_3) - i_q * np.sin(theta_e - _TWO_PI_OVER_3)
    return i_a, i_b


def q_current_from_phases(i_a, i_b, theta_e):
    """The q-axis (torque-producing) current [A] from two sensed phase currents [A]."""
    i_alpha = i_a
    i_beta = (i_a + 2.0 * i_b) * _INV_SQRT3
    return -i_alpha * np.sin(theta_e) + i_beta * np.cos(theta_e)

