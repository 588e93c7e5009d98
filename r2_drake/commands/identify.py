"""Identify a series-elastic drive's figures from its drive log (sensed signals only).

Estimates spring stiffness and damping, rotor inertia, Coulomb and viscous friction, winding
resistance and inductance and back-EMF constant (torque constant and gear ratio taken from
the log's description). Writes DIR/identified.yaml (an actuation overlay:
--set robot.actuation_overlay=DIR/identified.yaml), DIR/identify.json and DIR/identify.png,
and prints the table.
"""

from r2_drake.commands.common import add_out_argument
from r2_drake.identification.run import (
    DEFAULT_IDENTIFY_FILE,
    identify,
    load_identify_config,
    table,
    write_outputs,
)
from r2_drake.io.summary import format_table


def configure(parser) -> None:
    parser.add_argument("log", help="drive log: an MCAP (r2-sim joint-bench --excite writes "
                        "DIR/excitation.mcap) or a CSV with its .json description")
    parser.add_argument("--joint", required=True, help="the logged joint, e.g. "
                        "r2/left_leg/joint3")
    add_out_argument(parser, "identify")
    parser.add_argument("--config", default=str(DEFAULT_IDENTIFY_FILE),
                        help="identification YAML (schema "
                             "r2_drake.identification.run.IdentifyConfig)")


def run(args) -> int:
    result = identify(args.log, args.joint, load_identify_config(args.config))
    paths = write_outputs(result, args.out)
    print(format_table(table(result), title=f"identified: {args.joint} from {args.log}"))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
