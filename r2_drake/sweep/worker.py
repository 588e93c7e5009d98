"""One run on a Dask worker: the experiment as its own `python -m r2_drake` process (its
Python systems hold the GIL, and a crash takes down only that process), in a scratch
directory; every file it wrote comes back with the result, so workers need no filesystem
shared with the client.
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from r2_drake.sweep.task import CONFIG_NAME, RunTask

_TAIL = 40  # lines of the run's stderr kept in its result


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except ValueError:  # not on a Dask worker
        return f"{socket.gethostname()}:{os.getpid()}"


def _error(returncode: int | None, summary: dict | None, stderr: str) -> str | None:
    """None for a run that finished (exit 0, or 1 for a missed target) with its summary;
    otherwise what went wrong, with the last line the run printed to stderr."""
    last = next((line for line in reversed(stderr.splitlines()) if line.strip()), "")
    if returncode in (0, 1) and summary is not None:
        return None
    if returncode in (0, 1):
        return f"exit status {returncode} but no summary.json; {last}".rstrip("; ")
    if returncode < 0:
        return f"killed by signal {-returncode}; {last}".rstrip("; ")
    return f"exit status {returncode}: {last}"


def execute_run(task: RunTask) -> dict:
    """Run `task`; returns {run_id, returncode, error, summary, files: {name: bytes}, stdout,
    stderr, wall_s, worker}. Never raises for a failed run: the failure is in `error`."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"r2_sweep_{task.run_id}_") as scratch:
        config, out = Path(scratch) / CONFIG_NAME, Path(scratch) / "out"
        config.write_text(task.config_text, encoding="utf-8")
        command = [sys.executable, "-m", "r2_drake", task.experiment, *task.argv,
                   "--config", str(config), "--out", str(out)]
        try:
            done = subprocess.run(command, capture_output=True, text=True,
                                  timeout=task.timeout or None)
            returncode, stdout, stderr = done.returncode, done.stdout, done.stderr
        except subprocess.TimeoutExpired:  # the process is killed; its output is lost
            returncode, stdout, stderr = None, "", f"timed out after {task.timeout} s"
        files = {p.relative_to(out).as_posix(): p.read_bytes()
                 for p in sorted(out.rglob("*")) if p.is_file()} if out.is_dir() else {}
    summary = json.loads(files["summary.json"]) if "summary.json" in files else None
    error = (_error(returncode, summary, stderr) if returncode is not None
             else f"timed out after {task.timeout} s")
    return {"run_id": task.run_id, "returncode": returncode, "error": error,
            "summary": summary, "files": files, "stdout": stdout,
            "stderr": "\n".join(stderr.splitlines()[-_TAIL:]),
            "wall_s": time.perf_counter() - start, "worker": _worker_name()}
