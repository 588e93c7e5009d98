"""The tests' child processes, bounded in time.

`run` is `subprocess.run` for a test: the child leads a process group of its own, its output
goes to files rather than pipes (so a grandchild that outlives it, such as a Dask worker,
cannot keep the test waiting for the end of a pipe), and what is left of its group when it
ends, or when its time is up, is killed. A child still running at `timeout` fails the test with
the tail of its output, instead of stalling the suite.
"""

import os
import signal
import subprocess
import tempfile

TAIL = 3000  # characters of a timed-out child's output shown in the failure


def run(command, *, timeout: float, check: bool = False, text: bool = True,
        **options) -> subprocess.CompletedProcess:
    """`command` run to its end within `timeout` s; stdout and stderr are captured (str when
    `text`). Other `options` go to `subprocess.Popen` (cwd, env)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                   start_new_session=True, **options)
        try:
            returncode = process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            returncode = None
        finally:
            kill_group(process.pid)
            process.wait()
        stdout, stderr = (_read(f, text) for f in (out, err))
    if returncode is None:
        raise AssertionError(f"{_shown(command)} did not end within {timeout} s (killed); "
                             f"its stderr ends:\n{_tail(stderr)}\nits stdout ends:\n"
                             f"{_tail(stdout)}")
    if check and returncode != 0:
        raise AssertionError(f"{_shown(command)} exited {returncode}; its stderr ends:\n"
                             f"{_tail(stderr)}")
    return subprocess.CompletedProcess(command, returncode, stdout, stderr)


def kill_group(pid: int) -> None:
    """SIGKILL to every process left in the child's process group (its id is the pid)."""
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):  # nothing left of it
        pass


def _read(file, text: bool):
    file.seek(0)
    data = file.read()
    return data.decode(errors="replace") if text else data


def _tail(output) -> str:
    shown = output if isinstance(output, str) else output.decode(errors="replace")
    return shown[-TAIL:]


def _shown(command) -> str:
    return " ".join(str(part) for part in command)
