"""`r2-sim`: the project's command line. Each subcommand lives in `r2_drake.commands`."""

import argparse
import importlib
import sys

# Subcommand name -> module in r2_drake.commands exposing `configure(parser)` and `run(args)`.
COMMANDS = {
    "model-info": "model_info",
    "render": "render",
    "joint-bench": "joint_bench",
    "interact": "interact",
    "draw": "draw",
    "climb": "climb",
    "bench": "bench",
    "sweep": "sweep",
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="r2-sim", description=__doc__)
    subparsers = parser.add_subparsers(dest="command", required=True)
    modules = {}
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(f"r2_drake.commands.{module_name}")
        modules[name] = module
        module.configure(subparsers.add_parser(name, help=module.__doc__.splitlines()[0]))
    args = parser.parse_args(argv)
    try:
        return modules[args.command].run(args) or 0
    except ValueError as error:
        print(f"r2-sim {args.command}: error: {error}", file=sys.stderr)
        return 2
