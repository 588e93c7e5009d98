"""A run stopped with Ctrl-C ends cleanly: one line instead of a traceback, a readable MCAP,
a summary that says it was interrupted, and none of the previous run's files left beside it.
The run is stopped once its progress bar (its stderr on a pseudo-terminal) shows CUT_AT s of
simulated time, whatever the wall clock took to get there.
"""

import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

from mcap.reader import make_reader

CUT_AT = 0.5  # s of simulated time reached before the run is stopped: 25 RoboDyn ticks
STEPPING_TIMEOUT = 300.0  # s of wall time to get there (a first numba compile included)
SIM_TIME = re.compile(r" t (\d+\.\d+)/")  # the progress bar's simulated time


def _read(fd: int, timeout: float) -> str:
    """What the child wrote to the terminal within `timeout` s ("" at its end)."""
    if not select.select([fd], [], [], timeout)[0]:
        return ""
    try:
        return os.read(fd, 65536).decode(errors="replace")
    except OSError:  # the child closed the terminal
        return ""


def _tail(output: str) -> str:
    """The last progress lines, one a line (the bar redraws over itself with \\r)."""
    return output[-2000:].replace("\r", "\n")


def _wait_for_sim_time(process, fd: int, t: float, timeout: float) -> str:
    """The child's terminal output up to the progress line that shows simulated time >= t;
    fails, with that output, if the run ends or the wall-clock timeout passes first."""
    output, deadline = "", time.monotonic() + timeout
    while time.monotonic() < deadline:
        output += _read(fd, 0.2)
        if any(float(x) >= t for x in SIM_TIME.findall(output)):
            return output
        if process.poll() is not None:
            raise AssertionError(f"the run ended (status {process.returncode}) before t = {t} "
                                 f"s, before it was interrupted:\n{_tail(output)}")
    raise AssertionError(f"the run did not reach t = {t} s of simulated time within "
                         f"{timeout} s of wall time:\n{_tail(output)}")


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
        # Its stderr on a terminal, so that the progress bar reports the simulated time.
        terminal, child_end = pty.openpty()
        self.addCleanup(os.close, terminal)
        process = subprocess.Popen(
            [sys.executable, "-m", "r2_drake", "climb", "--config", "climb_legs.yaml",
             "--out", str(self.out), "--no-html"],
            stdout=subprocess.DEVNULL, stderr=child_end)
        os.close(child_end)
        self.addCleanup(process.wait)
        self.addCleanup(process.kill)  # a no-op once it has ended
        stderr = _wait_for_sim_time(process, terminal, CUT_AT, STEPPING_TIMEOUT)
        self.assertFalse((self.out / "stale_plot.png").exists())
        process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 120
        while process.poll() is None:  # read on, so that the child never blocks writing
            self.assertLess(time.monotonic(), deadline, "the run did not stop:\n" + _tail(stderr))
            stderr += _read(terminal, 0.2)
        stderr += "".join(iter(lambda: _read(terminal, 1.0), ""))
        summary = json.loads((self.out / "summary.json").read_text())
        run = summary["run"]
        self.assertTrue(run["interrupted"])
        self.assertGreaterEqual(run["stopped_at_s"], CUT_AT)
        self.assertLess(run["stopped_at_s"], 150.0)  # cut before its end
        self.assertEqual(len(run["run_id"]), 32)
        self.assertIn("climb", run["command"])
        self.assertEqual(len(run["config_hash"]), 64)
        log = self.out / "climb.mcap"
        with log.open("rb") as stream:
            reader = make_reader(stream)
            self.assertGreater(reader.get_summary().statistics.message_count, 0)
        with log.open("rb") as stream:
            # 50 Hz topics, cut after 25 ticks: the messages up to the cut are in the log.
            self.assertGreater(sum(1 for _ in make_reader(stream).iter_messages()), 10)


if __name__ == "__main__":
    unittest.main()
