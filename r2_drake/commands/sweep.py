"""Run a sweep or Monte Carlo campaign of one experiment on Dask (spec: diagrams/sweeps/).

Each run is its own process on a worker of a LocalCluster (default: one a core) or of the
cluster at --scheduler; outputs in DIR/runs/<run id>/, the table in DIR/results.parquet and
DIR/results.csv, plots in DIR/plots/, DIR/sweep.json, the spec's report in DIR/report.json.
Re-running resumes. Exit status 1 if a run failed or a report target was missed (a run that
missed its experiment's own target is a finished run).
"""

from pathlib import Path

from r2_drake.commands.common import add_out_argument, count
from r2_drake.errors import ConfigError
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.sweep.runner import run_sweep


def configure(parser) -> None:
    parser.add_argument("spec", type=Path, help="sweep spec YAML (schema "
                        "r2_drake.sweep.spec.SweepSpec); a bare name is looked up in "
                        "diagrams/sweeps/")
    add_out_argument(parser, "sweep")
    parser.add_argument("--scheduler", default=None,
                        help="address of a running Dask scheduler, e.g. tcp://HOST:8786 "
                             "(default: a LocalCluster on this machine)")
    parser.add_argument("--workers", type=count, default=None,
                        help="LocalCluster worker processes (default: one a core)")


def run(args) -> int:
    spec = args.spec
    if not spec.exists() and (DIAGRAMS_DIR / "sweeps" / spec).exists():
        spec = DIAGRAMS_DIR / "sweeps" / spec
    if not spec.exists():
        raise ConfigError(f"sweep spec {str(args.spec)!r} not found (nor in diagrams/sweeps/)")
    outcome = run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers)
    print(f"{len(outcome.rows)} runs ({outcome.ran} ran, {outcome.kept} kept), "
          f"{outcome.failed} failed; wrote {args.out / 'results.parquet'}, "
          f"{args.out / 'results.csv'}, {args.out / 'sweep.json'}, {args.out / 'plots'}/")
    return 1 if outcome.failed or outcome.report_passed is False else 0
