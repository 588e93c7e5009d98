"""What the subcommands share, so they cannot drift apart: the one `--out` rule (every
command writes into `--out`, default `out/<command>`), the experiments' `--params` and
`--no-html` arguments, the `--variant` choice and the exit status from the metrics."""

import argparse
import dataclasses
import math
import tempfile
from pathlib import Path

from r2_drake.errors import ConfigError
from r2_drake.io.summary import read_summary
from r2_drake.model.variants import VARIANTS
from r2_drake.station.config import load_station_config


def folder(text: str) -> Path:
    """An output folder: it may not exist yet, but it may not be a file."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file; give a folder")
    return path


def writable_folder(path: Path) -> None:
    """Create the output folder `path` and try a file in it, so that a command refuses an
    unwritable `--out` before it runs rather than failing when it writes its first file."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as error:
        raise ConfigError(f"--out {str(path)!r} is not a writable folder: "
                          f"{error.strerror or error}") from error


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number")
    return value


def positive_number(text: str) -> float:
    """A finite number > 0 (a duration in s)."""
    value = _finite(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r}: must be > 0")
    return value


def nonnegative_number(text: str) -> float:
    """A finite number >= 0 (a duration in s; 0: none)."""
    value = _finite(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"{text!r}: must be >= 0")
    return value


def count(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be >= 1")
    return value


def add_out_argument(parser, command: str) -> None:
    """`--out DIR`: where the command writes its files (created); default out/<command>."""
    parser.add_argument("--out", type=folder, default=Path("out") / command,
                        help="output directory, created if missing")


def add_set_argument(parser, example: str = "--set robodyn_period=0.01 "
                     "--set plant.sensors.seed=3") -> None:
    """`--set PATH=VALUE` (repeatable): one config value on top of --config."""
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                        help=f"override one field of the --config file, e.g. {example} "
                             "(repeatable; VALUE is YAML; checked like the file)")


def add_variant_argument(parser, default: str = "full") -> None:
    parser.add_argument("--variant", default=default, choices=VARIANTS,
                        help="R2 model: full, no_hands (fingers welded relaxed) or legs "
                             "(pelvis and climbing legs)")


def add_params_argument(parser, schema: str) -> None:
    """`--params FILE`: the experiment's parameters YAML of dataclass `schema` (dotted name)."""
    parser.add_argument("--params", default=None,
                        help=f"experiment parameters YAML (schema {schema}); default: built-in")


def add_experiment_arguments(parser, name: str, params_schema: str) -> None:
    """What every experiment command takes: --out, --config, --params, --set, --no-html."""
    add_out_argument(parser, name)
    parser.add_argument("--config", default=None,
                        help="station YAML (schema StationConfig; default: the params' "
                             "`station`); a bare name is looked up in diagrams/")
    add_params_argument(parser, params_schema)
    add_set_argument(parser)
    add_no_html_argument(parser)


def experiment_inputs(args, params_class, load_params, **overrides):
    """(station config, params) of an experiment command: the params file (or the
    defaults) with the command's own options that were given (`overrides` not None), the
    station YAML (--config, else the params' `station`) with the --set overrides."""
    params = load_params(args.params) if args.params else params_class()
    given = {key: value for key, value in overrides.items() if value is not None}
    if given:
        params = dataclasses.replace(params, **given)
    return load_station_config(args.config or params.station, args.set), params


def add_no_html_argument(parser) -> None:
    parser.add_argument("--no-html", action="store_true", help="skip the Meshcat recording")


INTERRUPTED = 130  # the shell's status for a run stopped by SIGINT


def experiment_status(result) -> int:
    """Prints what an experiment run wrote; its `exit_status`."""
    print("wrote " + ", ".join(str(path) for path in result.files.values()))
    return exit_status(result.files["summary"])


def exit_status(summary_path: Path) -> int:
    """From the run's summary.json: INTERRUPTED if the run was stopped, 1 if a metric missed
    its target, else 0 (a metric without a target does not fail)."""
    summary = read_summary(summary_path)
    if summary.get("run", {}).get("interrupted"):
        return INTERRUPTED
    return 1 if summary["passed"] is False else 0
