"""What the experiment subcommands (`interact`, `draw`, `climb`) share: the `--params` and
`--no-html` arguments and the exit status from the metrics, so they cannot drift apart."""


def add_params_argument(parser, schema: str) -> None:
    """`--params FILE`: the experiment's parameters YAML of dataclass `schema` (dotted name)."""
    parser.add_argument("--params", default=None,
                        help=f"experiment parameters YAML (schema {schema}); default: built-in")


def add_no_html_argument(parser) -> None:
    parser.add_argument("--no-html", action="store_true", help="skip the Meshcat recording")


def exit_status(metrics: dict) -> int:
    """0 if no metric failed (a metric without a `passed` verdict does not fail), else 1."""
    passed = all(getattr(m, "passed", None) is not False for m in metrics.values())
    return 0 if passed else 1
