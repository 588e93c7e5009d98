"""The test suite.

A test process still running after WATCHDOG_S prints every thread's stack to stderr and goes
on, so that a test that hangs names itself in the log; `make test` stops the whole suite at
its own time limit.
"""

import faulthandler

WATCHDOG_S = 900.0  # s: the suite takes about 2-4 min on 2 cores

faulthandler.dump_traceback_later(WATCHDOG_S, exit=False)
