"""A run stopped with Ctrl-C ends cleanly: one line instead of a traceback, a readable MCAP,
a summary that says it was interrupted, and none of the previous run's files left beside it.
"""

import json
import signal
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

from mcap.reader import make_reader


class InterruptTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self._tmp.cleanup)
        self.out = Path(self._tmp.name) / "climb"
        self.out.mkdir()
        # A previous run's outputs: they must not survive into this run's folder.
        (self.out / "summary.json").write_text(json.dumps({"passed": True}))
        (self.out / "stale_plot.png").write_bytes(b"old")

    def test_sigint_stops_the_run_cleanly(self):
        process = subprocess.Popen(
            [sys.executable, "-m", "r2_drake", "climb", "--out", str(self.out), "--no-html"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        log = self.out / "climb.mcap"
        deadline = time.monotonic() + 120
        while not (log.exists() and log.stat().st_size > 0):  # the run is stepping
            self.assertIsNone(process.poll(), "the run ended before it was interrupted")
            self.assertLess(time.monotonic(), deadline, "the run never started")
            time.sleep(0.2)
        # The log exists once the harness is built (its stop signals are caught by then).
        self.assertFalse((self.out / "stale_plot.png").exists())
        time.sleep(4.0)  # into the stepping
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=120)
        self.assertEqual(process.returncode, 130, stderr)
        self.assertNotIn("Traceback", stderr)
        self.assertIn("interrupted at t =", stderr)
        summary = json.loads((self.out / "summary.json").read_text())
        run = summary["run"]
        self.assertTrue(run["interrupted"])
        self.assertLess(run["stopped_at_s"], 150.0)  # cut before its end
        self.assertEqual(len(run["run_id"]), 32)
        self.assertIn("climb", run["command"])
        self.assertEqual(len(run["config_hash"]), 64)
        with log.open("rb") as stream:
            reader = make_reader(stream)
            self.assertGreater(reader.get_summary().statistics.message_count, 0)
        with log.open("rb") as stream:
            # 50 Hz topics: more than a few messages means the run was stepping when cut.
            self.assertGreater(sum(1 for _ in make_reader(stream).iter_messages()), 10)


if __name__ == "__main__":
    unittest.main()
