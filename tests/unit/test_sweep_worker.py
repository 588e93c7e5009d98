"""A Dask worker unpickling a sweep task imports `r2_drake.sweep.worker` (and `task`) only: it
starts the run's own process, so pulling in Drake there would delay every worker's first
run by the import (about 2 s), a fixed cost of every sweep."""

import sys
import unittest

from tests import processes

HEAVY = ("pydrake", "numpy", "r2_drake.station", "r2_drake.sweep.plan")


class WorkerImportTest(unittest.TestCase):
    def test_the_worker_module_imports_no_drake(self):
        code = ("import sys, r2_drake.sweep.worker; "
                f"print([m for m in {HEAVY!r} if m in sys.modules])")
        done = processes.run([sys.executable, "-c", code], timeout=120, check=True)
        self.assertEqual(done.stdout.strip(), "[]")


if __name__ == "__main__":
    unittest.main()
