"""The one shape of an experiment, and the runner every experiment command shares.

An experiment is three things:

- a params dataclass (`ClimbParams`, `DrawParams`, `InteractParams`): its arguments, typed
  YAML, with its targets;
- a `Script` subclass: built from the harness (it talks to the robot only through
  `self.robot`, the station's `Supervisor`, and acts on the world through `self.world`),
  its `run()` is a generator stepped by the `Sequencer` (it yields seconds to wait or a
  predicate to wait for), and it keeps what it did (steps, laps, times) for the analysis;
- an analysis, `analyse(harness, script) -> Analysis`: metrics against the targets, plots,
  and what else the summary says.

`run_experiment` builds the harness, runs the script to the end time, writes summary.json
and prints the table; it returns a `Result`, whose `passed` decides the command's exit status.
"""

import dataclasses
from collections.abc import Callable
from pathlib import Path

from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.experiments.sequencer import Sequencer
from r2_drake.io.summary import Metric, print_table, write_summary
from r2_drake.station import StationConfig


class Script:
    """Base of the experiments' scripts. `run()` is the generator (what the supervisor does);
    `observe(t)` is called every RoboDyn period before it steps (measurements the analysis
    needs: none by default); `message` says what stopped the script early ("": nothing)."""

    def __init__(self, harness: ExperimentHarness):
        self.robot = harness.supervisor
        self.world = harness.world
        self.period = harness.station.config.robodyn_period
        self.message = ""

    def run(self):
        raise NotImplementedError

    def observe(self, t: float) -> None:
        pass

    progress_unit = "step"

    def progress(self) -> tuple[int, int] | None:
        """(done, total) of the script's `progress_unit`s for the progress bar; None: the bar
        counts sim time."""
        return None


@dataclasses.dataclass(frozen=True)
class Analysis:
    """What an experiment's analysis makes of a finished run."""

    metrics: dict[str, Metric]
    files: dict[str, Path]  # plots by name
    info: dict  # the rest of summary.json's "info"
    message: str = ""  # "" when the script finished, else what stopped it


@dataclasses.dataclass(frozen=True)
class Result:
    """What every experiment run returns."""

    name: str
    metrics: dict[str, Metric]
    files: dict[str, Path]  # html, mcap, summary and the plots
    info: dict
    message: str
    script: object  # the script, with its records

    @property
    def passed(self) -> bool:
        return all(m.passed is not False for m in self.metrics.values()
                   if isinstance(m, Metric))


def run_experiment(name: str, config: StationConfig, out: Path, *, script: Callable,
                   analyse: Callable, end_time: float, record_html: bool = True,
                   extra_series=(), title: Callable | None = None) -> Result:
    """Run `script(harness)` to `end_time` (or its end) and analyse it; writes DIR/NAME.html,
    NAME.mcap, the plots and summary.json, and prints the metrics table."""
    out = Path(out)
    harness = ExperimentHarness(name, config, out, record_html=record_html,
                                extra_series=extra_series)
    running = script(harness)
    sequencer = Sequencer(running.run())

    def supervise(t: float) -> bool:
        running.observe(t)
        return sequencer(t)

    harness.run(end_time, supervise, unit=running.progress_unit,
                counts=running.progress if running.progress() is not None else None)
    files = harness.finish()
    analysis = analyse(harness, running)
    files.update(analysis.files)
    info = {"config": config.name, "variant": config.robot.variant, **analysis.info,
            "message": analysis.message, "wall_time_s": harness.wall_seconds}
    files["summary"] = write_summary(out / "summary.json", analysis.metrics, info,
                                     harness.run_record())
    print_table(analysis.metrics, title=title(running) if title else name)
    if analysis.message:
        print(f"{name}: {analysis.message}")
    return Result(name, analysis.metrics, files, info, analysis.message, running)
