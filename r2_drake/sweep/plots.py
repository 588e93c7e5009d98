"""One PNG per varied swept value: every scalar metric of the finished runs against it (Agg).
Text and boolean values are placed at 0, 1, 2, ... and labelled."""

import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after choosing the backend)


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(
        value)


def plot_sweep(table_rows: list[dict], swept: list[str], metrics: list[str],
               out_dir: Path) -> list[Path]:
    """DIR/plots/<path>.png for each swept path with at least one finished run."""
    done = [r for r in table_rows if r["error"] is None]
    metrics = [m for m in metrics if any(_number(r[m]) for r in done)]
    if not done or not metrics:
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for path in swept:
        values = [r[path] for r in done]
        labels = None
        if not all(_number(v) for v in values):
            labels = list(dict.fromkeys(str(v) for v in values))
            values = [labels.index(str(v)) for v in values]
        columns = min(len(metrics), 3)
        lines = math.ceil(len(metrics) / columns)
        figure, axes = plt.subplots(lines, columns, figsize=(4.2 * columns, 3.2 * lines),
                                    squeeze=False)
        for axis, metric in zip(axes.flat, metrics, strict=False):
            points = [(x, r[metric]) for x, r in zip(values, done, strict=True)
                      if _number(r[metric])]
            axis.plot([p[0] for p in points], [p[1] for p in points], "o", alpha=0.7)
            axis.set_title(metric, fontsize=9)
            axis.set_xlabel(path, fontsize=8)
            if labels is not None:
                axis.set_xticks(range(len(labels)), labels, fontsize=7)
            axis.grid(True, alpha=0.3)
        for axis in list(axes.flat)[len(metrics):]:
            axis.set_visible(False)
        figure.tight_layout()
        target = out_dir / (re.sub(r"[^\w.-]+", "_", path) + ".png")
        figure.savefig(target, dpi=90)
        plt.close(figure)
        paths.append(target)
    return paths
