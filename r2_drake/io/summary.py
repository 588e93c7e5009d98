"""A run's metrics: DIR/summary.json, and the same as an aligned table on the terminal.

A metric is a bare value or a `Metric` with a unit and, optionally, a target and whether it
was met (`Metric.at_most` / `Metric.at_least` fill both). JSON has no NaN or infinity: such a
value is written as null and named in the file's "notes", never silently dropped.
"""

import dataclasses
import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from r2_drake.io.mcap_log import jsonable

Value = float | int | bool | str


@dataclasses.dataclass(frozen=True)
class Metric:
    value: Value
    unit: str = ""
    target: str = ""  # the criterion as text, e.g. "<= 0.01"
    passed: bool | None = None  # None: no criterion

    @classmethod
    def at_most(cls, value: float, limit: float, unit: str = "") -> "Metric":
        value = float(value)
        return cls(value, unit, f"<= {limit:g}", bool(value <= limit))  # NaN fails

    @classmethod
    def at_least(cls, value: float, limit: float, unit: str = "") -> "Metric":
        value = float(value)
        return cls(value, unit, f">= {limit:g}", bool(value >= limit))


def _metric(name: str, metric) -> Metric:
    if not isinstance(metric, Metric):
        metric = Metric(metric)
    value = metric.value
    if isinstance(value, np.generic | np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):  # one number per step, per joint, ...
        value = [v.item() if isinstance(v, np.generic) else v for v in value]
        if not all(isinstance(v, bool | int | float) for v in value):
            raise ValueError(f"metric {name!r}: list values must be numbers: {value}")
    elif not isinstance(value, bool | int | float | str):
        raise ValueError(
            f"metric {name!r}: value of type {type(value).__name__}; must be a number, bool, "
            "str or a list of numbers"
        )
    return dataclasses.replace(metric, value=value)


def summary_record(metrics: Mapping[str, object], info: Mapping | None = None,
                   run: Mapping | None = None) -> dict:
    """The JSON-able summary: {"metrics": {name: {value, unit, target, passed}}, "passed",
    "notes", "info", "run"}; "passed" is True/False over the metrics with a target, else
    None. `info`: run facts (config, seed, durations), any JSON-able mapping; `run`: the run
    itself (id, start, command line, config hash, interrupted: the harness' run_record)."""
    record, notes = {}, []
    for name, metric in metrics.items():
        metric = _metric(name, metric)
        value = metric.value
        if isinstance(value, float) and not math.isfinite(value):
            notes.append(f"{name} was {value} (written as null)")
            value = None
        elif isinstance(value, list) and not all(math.isfinite(v) for v in value):
            notes.append(f"{name} had non-finite entries (written as null)")
            value = [v if math.isfinite(v) else None for v in value]
        entry = {"value": value}
        if metric.unit:
            entry["unit"] = metric.unit
        if metric.passed is not None:
            entry["target"] = metric.target
            entry["passed"] = metric.passed
        record[name] = entry
    verdicts = [e["passed"] for e in record.values() if "passed" in e]
    return {
        "metrics": record,
        "passed": all(verdicts) if verdicts else None,
        "notes": notes,
        "info": jsonable(info or {}),
        "run": jsonable(run or {}),
    }


def write_summary(path, metrics: Mapping[str, object], info=None, run=None) -> Path:
    """Writes summary.json (see `summary_record`); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(summary_record(metrics, info, run), indent=2, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")
    return path


def read_summary(path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def _format_value(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_format_value(v) for v in value) + "]"
    return str(value)


def format_table(metrics: Mapping[str, object], title: str = "") -> str:
    """metric | value | unit | target | pass, aligned; the last two only if some metric has
    a target."""
    record = summary_record(metrics)
    with_targets = record["passed"] is not None
    header = ["metric", "value", "unit"] + (["target", "pass"] if with_targets else [])
    rows = []
    for name, entry in record["metrics"].items():
        value = _metric(name, metrics[name]).value  # NaN shows as nan here, not None
        row = [name, _format_value(value), entry.get("unit", "")]
        if with_targets:
            passed = entry.get("passed")
            row += [entry.get("target", ""), "" if passed is None else ("yes" if passed else "NO")]
        rows.append(row)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):  # values align right, the rest left
        padded = [c.rjust(w) if i == 1 else c.ljust(w) for i, (c, w) in enumerate(zip(
            cells, widths, strict=True))]
        return "  ".join(padded).rstrip()

    out = ([title] if title else []) + [line(header), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in rows]
    if with_targets:
        out.append("all targets met" if record["passed"] else "SOME TARGETS MISSED")
    out += [f"note: {n}" for n in record["notes"]]
    return "\n".join(out)


def print_table(metrics: Mapping[str, object], title: str = "", stream=None) -> None:
    print(format_table(metrics, title), file=stream or sys.stdout)
