"""Run a sweep on Dask: a LocalCluster of one-thread worker processes on this machine, or any
running `dask.distributed` scheduler by address, with nothing else different.

Runs already recorded in DIR/runs/ without an error are kept; the others (missing, or recorded
with an error) are submitted. A failed run, even one whose worker died, becomes a row with its
error and never ends the sweep. The table, plots and DIR/sweep.json are written at the end
from every run's record, so they are the same whichever runs were resumed.
"""

import contextlib
import dataclasses
import importlib.metadata
import json
import logging
import os
import platform
import sys
import time
import uuid
from pathlib import Path

from r2_drake.errors import ConfigError
from r2_drake.sweep.plan import plan_runs
from r2_drake.sweep.plots import plot_sweep
from r2_drake.sweep.report import write_report
from r2_drake.sweep.results import TAIL_COLUMNS, read_record, rows, store_run, write_tables
from r2_drake.sweep.spec import load_sweep_spec
from r2_drake.sweep.task import RunTask
from r2_drake.sweep.worker import execute_run

WORKER_WAIT_S = 60.0  # s a cluster at --scheduler may take to have a worker (then refused)
_VERSIONS = ("r2_drake", "drake", "numpy", "dask", "distributed", "pyarrow")


@dataclasses.dataclass(frozen=True)
class SweepOutcome:
    rows: list[dict]  # the results table
    ran: int  # runs submitted this time
    kept: int  # runs kept from an earlier invocation
    failed: int  # rows with an error
    scheduler: str  # the Dask scheduler's address
    report_passed: bool | None  # every target of the spec's report met; None: no target


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None):
    """A `distributed.Client` on `scheduler`, or on a LocalCluster of `workers` processes
    (default: one a core), one thread each; closed (and the cluster stopped) on exit."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise ConfigError("--workers sizes the local cluster; the cluster at --scheduler "
                              "has its own workers")
        try:
            client = Client(scheduler, timeout=30)
        except OSError as error:  # refused, unreachable, timed out
            raise ConfigError(f"--scheduler {scheduler}: cannot connect: {error}") from error
        with client:
            try:  # runs submitted to a cluster without workers would wait forever
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError as error:
                raise ConfigError(f"--scheduler {scheduler}: no worker joined within "
                                  f"{WORKER_WAIT_S:.0f} s") from error
            yield client
        return
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise ConfigError(f"--workers = {workers}; must be >= 1")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.CRITICAL) as cluster, \
            Client(cluster) as client:
        yield client


class _Progress:
    """`sweep [#####.....] 3/8 runs  1 failed  wall 12 s` redrawn on a terminal; elsewhere
    one line per finished run."""

    def __init__(self, total: int, done: int, stream):
        self._total, self._done, self._failed = total, done, 0
        self._stream, self._start = stream, time.monotonic()
        self._tty = bool(getattr(stream, "isatty", lambda: False)())

    def update(self, record: dict) -> None:
        self._done += 1
        self._failed += record["error"] is not None
        verdict = {True: "passed", False: "missed a target", None: "done"}[record["passed"]]
        verdict = f"FAILED: {record['error']}" if record["error"] else verdict
        if self._tty:
            width = 30
            filled = round(width * self._done / max(self._total, 1))
            self._stream.write(f"\rsweep [{'#' * filled}{'.' * (width - filled)}] "
                               f"{self._done}/{self._total} runs  {self._failed} failed  "
                               f"wall {time.monotonic() - self._start:.0f} s")
            if self._done == self._total:
                self._stream.write("\n")
        else:
            self._stream.write(f"sweep {self._done}/{self._total}: run {record['run_id']} "
                               f"{verdict} ({record['wall_s']:.1f} s on {record['worker']})\n")
        self._stream.flush()


def _lost_run(task: RunTask, error: BaseException) -> dict:
    """The result of a run whose task itself failed (its worker died, ...)."""
    return {"run_id": task.run_id, "returncode": None, "summary": None, "files": {},
            "stdout": "", "stderr": "", "wall_s": float("nan"), "worker": "",
            "error": f"{type(error).__name__}: {error}"}


def _versions() -> dict:
    found = {"python": platform.python_version()}
    for name in _VERSIONS:
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            found[name] = importlib.metadata.version(name)
    return found


def run_sweep(spec_file: str | Path, out: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, stream=None) -> SweepOutcome:
    """Run every missing run of the spec, then write DIR/results.parquet, results.csv,
    plots/, sweep.json and, when the spec has a report, report.json."""
    stream = stream or sys.stderr
    out = Path(out)
    spec = load_sweep_spec(spec_file)
    tasks = plan_runs(spec, spec_file)
    records = {t.run_id: read_record(out, t.run_id) for t in tasks}
    kept = {i for i, r in records.items() if r is not None and r["error"] is None}
    missing = [t for t in tasks if t.run_id not in kept]
    start = time.perf_counter()
    with dask_client(scheduler, workers) as client:
        address = client.scheduler.address
        stream.write(f"sweep: {len(tasks)} runs ({len(kept)} kept), scheduler {address}, "
                     f"{len(client.scheduler_info()['workers'])} workers\n")
        progress = _Progress(len(tasks), len(kept), stream)
        from distributed import as_completed

        tag = uuid.uuid4().hex[:8]  # keys unique on a shared cluster
        futures = {client.submit(execute_run, t, key=f"r2-run-{t.run_id}-{tag}", pure=False):
                   t for t in missing}
        for future in as_completed(futures):
            task = futures[future]
            try:
                result = future.result()
            except Exception as error:  # the run's failure is its row, whatever it was
                result = _lost_run(task, error)
            records[task.run_id] = store_run(out, task, result)
            progress.update(records[task.run_id])
    table = rows([records[t.run_id] for t in tasks])
    write_tables(table, out)
    swept = [c for t in tasks[:1] for c in t.values]
    metrics = [c for c in (table[0] if table else {}) if c not in
               ("run_id", *swept, *TAIL_COLUMNS)]
    varied = [c for c in swept if len({json.dumps(t.values[c]) for t in tasks}) > 1]
    plot_sweep(table, varied, metrics, out / "plots")
    failed = sum(r["error"] is not None for r in table)
    report_passed = write_report(spec.report, table, out) if spec.report else None
    (out / "sweep.json").write_text(json.dumps({
        "spec_file": str(Path(spec_file).resolve()), "spec": dataclasses.asdict(spec),
        "scheduler": address, "versions": _versions(),
        "totals": {"runs": len(table), "ran": len(missing), "kept": len(kept),
                   "failed": failed,
                   "passed": sum(r["passed"] is True for r in table),
                   "missed_a_target": sum(r["passed"] is False for r in table),
                   "wall_s": time.perf_counter() - start},
    }, indent=2) + "\n", encoding="utf-8")
    return SweepOutcome(table, len(missing), len(kept), failed, address, report_passed)
