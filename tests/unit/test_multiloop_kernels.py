"""The compiled kernels' phase transforms equal the numpy convention bit for bit.

`multiloop/phase_currents.py` is the convention (numpy, elementwise); the CurrentLoop's
kernel and the phase-current sensor's kernel carry their own compiled scalar copies (numba's
cache cannot follow a call into another file). This pins them to it, and with it the one
assumption that is about the machine, not the code: numba's (libm's) sin and cos equal
numpy's (SIMD) ones here. numpy's tanh does not match libm's, which is why the VelocityLoop
passes numpy's in.
"""

import importlib
import pkgutil
import types
import unittest

import numpy as np
from numba.core.registry import CPUDispatcher

from r2_drake.multiloop import kernels
from r2_drake.multiloop.kernels import current as current_kernels
from r2_drake.multiloop.phase_currents import phase_currents_from_q, q_current_from_phases
from r2_drake.plant import kernels as sensor_kernels


class PhaseTransformTest(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(3)
        self.theta = np.concatenate((rng.uniform(-10, 10, 5000), rng.uniform(-1e5, 1e5, 5000)))
        self.i_a, self.i_b = rng.normal(0, 20, (2, self.theta.size))

    def test_current_loop_park_equals_the_convention(self):
        compiled = np.array([current_kernels.q_current_from_phases(a, b, t) for a, b, t in
                             zip(self.i_a, self.i_b, self.theta, strict=True)])
        np.testing.assert_array_equal(compiled,
                                      q_current_from_phases(self.i_a, self.i_b, self.theta))

    def test_sensor_projection_equals_the_convention(self):
        compiled = np.array([sensor_kernels.phase_currents_from_q(i, t) for i, t in
                             zip(self.i_a, self.theta, strict=True)])
        numpy_a, numpy_b = phase_currents_from_q(self.i_a, self.theta)
        np.testing.assert_array_equal(compiled[:, 0], numpy_a)
        np.testing.assert_array_equal(compiled[:, 1], numpy_b)

    def test_round_trip(self):
        i_a, i_b = phase_currents_from_q(self.i_a, self.theta)
        np.testing.assert_allclose(q_current_from_phases(i_a, i_b, self.theta), self.i_a,
                                   rtol=0, atol=1e-9)


class CacheScopeTest(unittest.TestCase):
    def test_no_kernel_calls_a_compiled_function_of_another_file(self):
        """numba's cache follows only the defining file: a call into another module's kernel
        would keep its old code after an edit there."""
        for info in pkgutil.iter_modules(kernels.__path__):
            module = importlib.import_module(f"{kernels.__name__}.{info.name}")
            for name, value in vars(module).items():
                if not isinstance(value, CPUDispatcher):
                    continue
                for called in value.py_func.__code__.co_names:
                    target = vars(module).get(called)
                    if isinstance(target, types.ModuleType):  # module.kernel(...)
                        self.assertFalse(target.__name__.startswith("r2_drake"),
                                         f"{info.name}.{name} calls into {target.__name__}")
                    if isinstance(target, CPUDispatcher):
                        with self.subTest(kernel=f"{info.name}.{name}", calls=called):
                            self.assertEqual(target.py_func.__module__, module.__name__)


if __name__ == "__main__":
    unittest.main()
