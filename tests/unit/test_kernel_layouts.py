"""The kernels' named layouts (`r2_drake/layout.py`): tables built by row name, the field
numbers the kernels compute offsets with agreeing with the Layouts the ports use, and a
kernel's cached code recompiled when the layouts it was compiled with have changed."""

import types
import unittest

import numpy as np

from r2_drake import layout


class KernelLayoutTest(unittest.TestCase):
    def test_table_rows_by_name(self):
        rows = layout.fields("b", "a")
        np.testing.assert_array_equal(layout.table(rows, a=[1.0, 2.0], b=[3.0, 4.0]),
                                      [[3.0, 4.0], [1.0, 2.0]])
        with self.assertRaisesRegex(KeyError, r"\['a'\] missing"):
            layout.table(rows, b=[3.0])
        with self.assertRaisesRegex(KeyError, r"\['c'\] unknown"):
            layout.table(rows, a=[1.0], b=[3.0], c=[0.0])

    def test_kernel_offsets_match_the_layouts(self):
        """A kernel finds field f of a bundle at f * n (n-entry fields first), the
        breadcrumbs after a bundle's n-entry fields and the changed flag after them."""
        n = 3
        for field_set, bundle in ((layout.CURRENT, layout.current(n)),
                                  (layout.VELOCITY, layout.velocity(n)),
                                  (layout.TORQUE, layout.torque(n)),
                                  (layout.POSITION, layout.position(n)),
                                  (layout.IMPEDANCE, layout.impedance(n)),
                                  (layout.SENSED, layout.sensed(n, series_elastic=True)),
                                  (layout.ENCODER, layout.encoder(n)),
                                  (layout.DYNAMICS, layout.dynamics(n))):
            for name, number in field_set._asdict().items():
                self.assertEqual(bundle.slice(name).start, number * n, name)
        for bundle, start in ((layout.position(n), layout.POSITION.crumbs_next * n),
                              (layout.impedance(n), layout.IMPEDANCE.crumbs_next * n),
                              (layout.reference(n), len(layout.REFERENCE) * n)):
            self.assertEqual(bundle.slice("crumbs_next"),
                             slice(start, start + layout.crumbs_size(n)))
            self.assertEqual(bundle.slice("crumbs_changed").start,
                             start + layout.crumbs_size(n))
            self.assertEqual(bundle.size, start + layout.crumbs_size(n) + 1)

    def test_stale_kernels_recompiled(self):
        """Compiled against other layouts (the fingerprint its probe returns), the probe and
        every kernel of the module are recompiled; kernels it imported are left alone."""
        recompiled = []

        class Kernel:
            def __init__(self, module, returns=None):
                self.py_func = types.SimpleNamespace(__module__=module)
                self._returns = returns

            def __call__(self):
                return self._returns

            def recompile(self):
                recompiled.append(self)

        mine, imported = Kernel("kernels.mine"), Kernel("kernels.other")
        namespace = {"__name__": "kernels.mine", "law": mine, "helper": imported, "rows": 3}
        for stale in (False, True):
            recompiled.clear()
            probe = Kernel("kernels.mine", returns=layout.FINGERPRINT + stale)
            layout.recompile_if_stale(namespace, probe)
            self.assertEqual(recompiled, [probe, mine] if stale else [])


if __name__ == "__main__":
    unittest.main()
