"""The compiled kernels give numpy's results bit for bit where they use transcendentals.

The golden trace (`test_golden_trace.py`) pins the whole chain; this pins the one assumption
under it that is about the machine, not the code: numba's (libm's) sin and cos equal numpy's
(SIMD) ones, elementwise, so the compiled phase transforms match the numpy ones exactly.
numpy's tanh does not match libm's here, which is why the VelocityLoop passes numpy's in.
"""

import unittest

import numpy as np

from r2_drake.multiloop.phase_currents import phase_currents_from_q, q_current_from_phases


class PhaseTransformTest(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(3)
        self.theta = np.concatenate((rng.uniform(-10, 10, 5000), rng.uniform(-1e5, 1e5, 5000)))
        self.i_a, self.i_b = rng.normal(0, 20, (2, self.theta.size))

    def test_scalar_kernels_equal_numpy_arrays(self):
        numpy_q = q_current_from_phases.py_func(self.i_a, self.i_b, self.theta)
        compiled_q = np.array([q_current_from_phases(a, b, t) for a, b, t in
                               zip(self.i_a, self.i_b, self.theta, strict=True)])
        np.testing.assert_array_equal(compiled_q, numpy_q)
        numpy_a, numpy_b = phase_currents_from_q.py_func(self.i_a, self.theta)
        compiled = np.array([phase_currents_from_q(i, t) for i, t in
                             zip(self.i_a, self.theta, strict=True)])
        np.testing.assert_array_equal(compiled[:, 0], numpy_a)
        np.testing.assert_array_equal(compiled[:, 1], numpy_b)

    def test_round_trip(self):
        i_a, i_b = phase_currents_from_q(self.i_a, self.theta)
        np.testing.assert_allclose(q_current_from_phases(i_a, i_b, self.theta), self.i_a,
                                   rtol=0, atol=1e-9)


if __name__ == "__main__":
    unittest.main()
