"""A sweep's campaign figures: statistics of a metric over the runs (or the ratio of two
selections, e.g. path error at 50 Hz / at 500 Hz), each with an optional target, written to
DIR/report.json in the summary format and printed as its table."""

import dataclasses
import math
import typing
from pathlib import Path

from r2_drake.errors import ConfigError
from r2_drake.io.summary import Metric, print_table, write_summary

STATS = ("max", "min", "mean", "nonfinite", "failed")


@dataclasses.dataclass
class ReportFigure:
    name: str = ""  # the figure's name in DIR/report.json
    metric: str = ""  # a metric of the runs' summary.json (not needed by stat: failed)
    # Over the selected runs: max | min | mean of the metric over the finished runs (a list
    # metric counts each entry), nonfinite (finished runs where it, or an entry of it, is NaN,
    # null or absent), failed (runs with an error).
    stat: str = "max"
    where: dict[str, typing.Any] = dataclasses.field(default_factory=dict)  # path: value; {}: all
    divide_by: dict[str, typing.Any] = dataclasses.field(default_factory=dict)  # {}: no ratio
    at_most: float | None = None  # target
    at_least: float | None = None  # target
    unit: str = ""

    def check(self, index: int, swept: set) -> None:
        where = f"report[{index}]"
        if not self.name:
            raise ConfigError(f"{where}.name: empty")
        if self.stat not in STATS:
            raise ConfigError(f"{where}.stat = {self.stat!r}; allowed: {list(STATS)}")
        if not self.metric and self.stat != "failed":
            raise ConfigError(f"{where}.metric: empty (needed by stat {self.stat!r})")
        for field in ("where", "divide_by"):
            unknown = set(getattr(self, field)) - swept
            if unknown:
                raise ConfigError(f"{where}.{field}: {sorted(unknown)} not swept; swept: "
                                  f"{sorted(swept)}")
        if self.at_most is not None and self.at_least is not None:
            raise ConfigError(f"{where}: give at_most or at_least, not both")


def _numbers(value) -> list[float]:
    values = value if isinstance(value, list) else [value]
    return [float(v) for v in values if isinstance(v, int | float) and not isinstance(v, bool)
            and math.isfinite(v)]


def _finite(value) -> bool:
    values = value if isinstance(value, list) else [value]
    return all(_numbers(v) for v in values)


def _stat(figure: ReportFigure, rows: list[dict]) -> float:
    if figure.stat == "failed":
        return float(sum(r["error"] is not None for r in rows))
    values = [r.get(figure.metric) for r in rows if r["error"] is None]
    if figure.stat == "nonfinite":
        return float(sum(not _finite(v) for v in values))
    numbers = [x for v in values for x in _numbers(v)]
    if not numbers:
        return math.nan
    return {"max": max, "min": min, "mean": lambda n: sum(n) / len(n)}[figure.stat](numbers)


def figure_value(figure: ReportFigure, rows: list[dict]) -> float:
    def select(match: dict) -> list[dict]:
        return [r for r in rows if all(r.get(k) == v for k, v in match.items())]

    value = _stat(figure, select(figure.where))
    if figure.divide_by:
        denominator = _stat(figure, select(figure.divide_by))
        value = value / denominator if denominator else math.nan
    return value


def write_report(figures: list[ReportFigure], rows: list[dict], out: Path) -> bool | None:
    """DIR/report.json and its table on stdout; returns whether every target was met (None:
    no figure has a target)."""
    metrics = {}
    for figure in figures:
        value = figure_value(figure, rows)
        if figure.at_most is not None:
            metrics[figure.name] = Metric.at_most(value, figure.at_most, figure.unit)
        elif figure.at_least is not None:
            metrics[figure.name] = Metric.at_least(value, figure.at_least, figure.unit)
        else:
            metrics[figure.name] = Metric(value, figure.unit)
    write_summary(out / "report.json", metrics,
                  info={"figures": [dataclasses.asdict(f) for f in figures]})
    print_table(metrics, title=f"sweep report ({len(rows)} runs)")
    verdicts = [m.passed for m in metrics.values() if m.passed is not None]
    return all(verdicts) if verdicts else None
