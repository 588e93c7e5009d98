"""Run ARGOS simulated-microgravity climbing (paper IV-A): hand over hand along handrails.

Writes DIR/climb.html (open it in a browser; it plays offline), DIR/climb.mcap, PNG plots and
DIR/summary.json, and prints the metrics table. Exit status 1 if a target was missed (the
files are written either way).
"""

import dataclasses

from r2_drake.commands.common import (
    add_no_html_argument,
    add_out_argument,
    add_params_argument,
    add_set_argument,
    count,
    exit_status,
    positive_number,
)
from r2_drake.experiments.climb import run as run_climb
from r2_drake.experiments.climb_params import ClimbParams, load_climb_params
from r2_drake.station.config import load_station_config


def configure(parser) -> None:
    add_out_argument(parser, "climb")
    parser.add_argument("--steps", type=count, default=None,
                        help="climbing steps (>= 1; default: the params' step count)")
    add_params_argument(parser, "r2_drake.experiments.climb.ClimbParams")
    parser.add_argument("--config", default=None,
                        help="station YAML (default: the params' station, diagrams/climb.yaml)")
    parser.add_argument("--end-time", type=positive_number, default=150.0,
                        help="simulated seconds at most (s)")
    add_set_argument(parser)
    add_no_html_argument(parser)


def run(args) -> int:
    params = load_climb_params(args.params) if args.params else ClimbParams()
    if args.steps is not None:
        params = dataclasses.replace(params, steps=args.steps)
    config = load_station_config(args.config or params.station, args.set)
    climb, metrics = run_climb(params=params, config=config, out=args.out,
                               end_time=args.end_time, record_html=not args.no_html)
    html = args.out / "climb.html"
    if html.exists():
        print(f"open {html.resolve()} in a browser to play the run back")
    return exit_status(args.out / "summary.json")
