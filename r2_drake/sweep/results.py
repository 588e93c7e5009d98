"""A sweep's results: each run's record (DIR/runs/<id>/run.json, written last, so a run with
a record is done) and the table of all runs, one row each, as Parquet and CSV.

Columns: run_id, every swept path (and `sample`), every metric of the runs' summary.json
(a list metric stays a list in Parquet and is JSON text in CSV), passed, wall_s, worker, error.
"""

import csv
import json
import math
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from r2_drake.sweep.task import CONFIG_NAME, RunTask

RECORD_NAME = "run.json"
TAIL_COLUMNS = ("passed", "wall_s", "worker", "error")


def store_run(out: Path, task: RunTask, result: dict) -> dict:
    """Write a run's files, logs and config into DIR/runs/<id>/, then its record; returns
    the record."""
    run_dir = out / "runs" / task.run_id
    run_dir.mkdir(parents=True, exist_ok=True)
    for name, data in result["files"].items():
        (run_dir / name).parent.mkdir(parents=True, exist_ok=True)
        (run_dir / name).write_bytes(data)
    (run_dir / CONFIG_NAME).write_text(task.config_text, encoding="utf-8")
    (run_dir / "stdout.txt").write_text(result["stdout"], encoding="utf-8")
    (run_dir / "stderr.txt").write_text(result["stderr"], encoding="utf-8")
    summary = result["summary"] or {}
    record = {
        "run_id": task.run_id, "index": task.index, "values": task.values,
        "metrics": {name: entry["value"] for name, entry in summary.get("metrics", {}).items()},
        "passed": summary.get("passed"), "wall_s": result["wall_s"],
        "worker": result["worker"], "error": result["error"],
        "returncode": result["returncode"],
    }
    temporary = run_dir / (RECORD_NAME + ".tmp")
    temporary.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, run_dir / RECORD_NAME)
    return record


def read_record(out: Path, run_id: str) -> dict | None:
    path = out / "runs" / run_id / RECORD_NAME
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def rows(records: list[dict]) -> list[dict]:
    """One row per record, in record order, every row with every column (None if absent)."""
    flat = [{"run_id": r["run_id"], **r["values"], **r["metrics"],
             **{c: r[c] for c in TAIL_COLUMNS}} for r in records]
    columns = ["run_id"]
    for row in flat:
        columns += [c for c in row if c not in columns and c not in TAIL_COLUMNS]
    columns += TAIL_COLUMNS
    return [{c: row.get(c) for c in columns} for row in flat]


def _csv_cell(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)


def write_tables(table_rows: list[dict], out: Path) -> tuple[Path, Path]:
    """DIR/results.parquet and DIR/results.csv; returns both paths."""
    parquet, text = out / "results.parquet", out / "results.csv"
    columns = list(table_rows[0]) if table_rows else []
    arrays = {}
    for column in columns:
        values = [row[column] for row in table_rows]
        if any(isinstance(v, list) and any(isinstance(x, list | dict) for x in v)
               for v in values):  # a swept nested value (a handrail layout): its JSON text
            values = [None if v is None else json.dumps(v) for v in values]
        elif any(isinstance(v, list) for v in values):  # per-step metrics: lists of floats
            values = [None if v is None else [float("nan") if x is None else float(x)
                                              for x in v] for v in values]
        elif any(isinstance(v, float) for v in values) and all(
                v is None or (isinstance(v, int | float) and not isinstance(v, bool))
                for v in values):
            values = [None if v is None else float(v) for v in values]
        arrays[column] = pa.array(values)
    pq.write_table(pa.table(arrays), parquet)
    with text.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        writer.writerows([_csv_cell(row[c]) for c in columns] for row in table_rows)
    return parquet, text
