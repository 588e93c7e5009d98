"""`r2-sim`: the project's command line. Each subcommand lives in `r2_drake.commands`.

A refused input (a `ConfigError`: a bad value, file or option) is one line on stderr and exit
status 2; any other error is a bug and keeps its traceback."""

import argparse
import importlib
import sys

from r2_drake.commands.common import writable_folder
from r2_drake.errors import ConfigError

# Subcommand name -> module in r2_drake.commands exposing `configure(parser)` and `run(args)`.
COMMANDS = {
    "model-info": "model_info",
    "render": "render",
    "export": "export",
    "joint-bench": "joint_bench",
    "identify": "identify",
    "interact": "interact",
    "draw": "draw",
    "climb": "climb",
    "bench": "cost_bench",
    "faults": "faults",
    "sweep": "sweep",
}


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter,
                     argparse.RawDescriptionHelpFormatter):
    """Every option's default shown (unless it is none or off, or the help names it); the
    commands' docstrings as written."""

    def _get_help_string(self, action):
        if action.default in (None, False) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def _summary(doc: str) -> str:
    """A docstring's first paragraph on one line (the subcommand's one-line help)."""
    return " ".join(doc.strip().split("\n\n")[0].split())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="r2-sim", description=__doc__,
                                     formatter_class=_HelpFormatter)
    subparsers = parser.add_subparsers(dest="command", required=True)
    modules = {}
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(f"r2_drake.commands.{module_name}")
        modules[name] = module
        module.configure(subparsers.add_parser(
            name, help=_summary(module.__doc__), description=module.__doc__,
            formatter_class=_HelpFormatter))
    args = parser.parse_args(argv)
    try:
        if getattr(args, "out", None) is not None:
            writable_folder(args.out)
        return modules[args.command].run(args) or 0
    except ConfigError as error:  # a refused input; any other exception is a bug: traceback
        print(f"r2-sim {args.command}: error: {error}", file=sys.stderr)
        return 2
