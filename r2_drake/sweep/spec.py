"""The sweep spec: one typed YAML document names the experiment, its base config and
arguments, the grid of dotted config paths and the seeded random samples.

Refused with the field named, like every config: unknown keys and wrong types by the schema
walk of `r2_drake.yaml_config`, bad config paths and values against the experiment's config
schema (`StationConfig`, or `JointBenchConfig` for the joint bench), bad arguments by the
experiment's own argument parser.
"""

import argparse
import dataclasses
import importlib
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load

from r2_drake.config_paths import check_value
from r2_drake.errors import ConfigError
from r2_drake.joint_bench.config import JointBenchConfig
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.station.config import StationConfig
from r2_drake.sweep.report import ReportFigure
from r2_drake.yaml_config import check_fits


@dataclasses.dataclass(frozen=True)
class Experiment:
    command: str  # module in r2_drake.commands
    schema: type  # the config's schema
    default_config: str  # in diagrams/
    has_html: bool  # takes --no-html


EXPERIMENTS = {
    "climb": Experiment("climb", StationConfig, "climb.yaml", True),
    "draw": Experiment("draw", StationConfig, "draw.yaml", True),
    "interact": Experiment("interact", StationConfig, "interact.yaml", True),
    "joint-bench": Experiment("joint_bench", JointBenchConfig, "joint_bench.yaml", False),
}
_SWEEP_ARGS = ("out", "config", "no_html")  # set by the sweep, per run


@dataclasses.dataclass
class RandomSamples:
    samples: int = 0  # seeded samples added to each grid point (the same k-th at every point)
    seed: int = 0  # of the sample generator
    uniform: dict[str, list[float]] = dataclasses.field(default_factory=dict)  # path: [lo, hi]
    integers: dict[str, list[int]] = dataclasses.field(default_factory=dict)  # [lo, hi] both in

    def check(self, schema, grid_paths: set) -> None:
        """ValueError naming the field: ranges as [low, high], paths valid in `schema` and
        not swept by the grid too."""
        if self.samples < 0:
            raise ConfigError(f"random.samples = {self.samples}; must be >= 0")
        if self.samples == 0 and (self.uniform or self.integers):
            raise ConfigError("random.samples = 0, but random.uniform or random.integers is given")
        both = set(self.uniform) & set(self.integers)
        if both:
            raise ConfigError(f"random: {sorted(both)} in both uniform and integers")
        for kind, ranges in (("uniform", self.uniform), ("integers", self.integers)):
            for path, bounds in ranges.items():
                if len(bounds) != 2 or not bounds[0] <= bounds[1]:
                    raise ConfigError(f"random.{kind}.{path} = {bounds}; expected [low, high] "
                                      "with low <= high")
                if path in grid_paths:
                    raise ConfigError(f"random.{kind}.{path}: also in grid")
                for bound in bounds:
                    check_value(schema, path, bound)


@dataclasses.dataclass
class SweepSpec:
    experiment: str = ""  # climb | draw | interact | joint-bench
    config: str = ""  # base config: beside the spec, else in diagrams/; "": the experiment's
    # The experiment's own arguments, as on its command line ({laps: 1} is --laps 1).
    args: dict[str, bool | int | float | str] = dataclasses.field(default_factory=dict)
    html: bool = False  # keep each run's Meshcat recording
    grid: dict[str, list[typing.Any]] = dataclasses.field(default_factory=dict)  # path: values
    random: RandomSamples = dataclasses.field(default_factory=RandomSamples)
    timeout: float = 0.0  # s of wall time per run before it is stopped as failed; 0: none
    report: list[ReportFigure] = dataclasses.field(default_factory=list)  # campaign figures

    def check(self) -> None:
        """ValueError naming the field for what the types cannot rule out."""
        if self.experiment not in EXPERIMENTS:
            raise ConfigError(f"experiment = {self.experiment!r}; allowed: {list(EXPERIMENTS)}")
        schema = EXPERIMENTS[self.experiment].schema
        if not self.timeout >= 0:
            raise ConfigError(f"timeout = {self.timeout}; must be >= 0 (s)")
        for path, values in self.grid.items():
            if not values:
                raise ConfigError(f"grid.{path}: no values")
            for index, value in enumerate(values):
                check_value(schema, path, value)
                if value in values[:index]:
                    raise ConfigError(f"grid.{path}: value {value!r} repeated")
        self.random.check(schema, set(self.grid))
        swept = {*self.grid, *self.random.uniform, *self.random.integers}
        if self.random.samples:
            swept.add("sample")
        for index, figure in enumerate(self.report):
            figure.check(index, swept)
        self.argv()  # refuses arguments the experiment does not take

    def argv(self) -> list[str]:
        """The experiment's arguments as command-line words, checked by its own parser."""
        words = []
        for key, value in self.args.items():
            if key in _SWEEP_ARGS:
                raise ConfigError(f"args.{key}: set by the sweep for each run"
                                  + ("; use html: true" if key == "no_html" else ""))
            flag = "--" + key.replace("_", "-")
            if value is True:
                words.append(flag)
            elif value is not False:
                words += [flag, str(value)]
        parser = _RaisingParser(prog=f"r2-sim {self.experiment}")
        importlib.import_module(f"r2_drake.commands.{EXPERIMENTS[self.experiment].command}"
                                ).configure(parser)
        try:
            parser.parse_args([*words, "--out", "out", "--config", "config.yaml"])
        except ValueError as error:
            raise ConfigError(f"args: {error}") from error
        if not self.html and EXPERIMENTS[self.experiment].has_html:
            words.append("--no-html")
        return words


class _RaisingParser(argparse.ArgumentParser):
    def error(self, message):
        raise ConfigError(message)


def load_sweep_spec(filename: str | Path) -> SweepSpec:
    """Read and check a sweep spec; errors name the file and the field."""
    try:
        document = yaml_load(filename=str(filename))
        check_fits(SweepSpec, document)
        document = dict(document)
        document["random"] = RandomSamples(**document.get("random", {}))
        document["report"] = [ReportFigure(**f) for f in document.get("report", [])]
        spec = SweepSpec(**document)
        spec.check()
    except (RuntimeError, ValueError, TypeError) as error:
        raise ConfigError(f"{filename}: {error}") from error
    return spec


def base_config_path(spec: SweepSpec, spec_file: str | Path) -> Path:
    """The spec's base config: beside the spec file, else in diagrams/."""
    name = spec.config or EXPERIMENTS[spec.experiment].default_config
    for path in (Path(spec_file).parent / name, DIAGRAMS_DIR / name):
        if path.is_file():
            return path
    raise ConfigError(f"{spec_file}: config = {name!r} not found beside the spec nor in "
                      f"{DIAGRAMS_DIR}")
