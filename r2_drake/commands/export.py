"""Write an R2 variant as a URDF or SDFormat file for other tools (RViz, Foxglove, MuJoCo).

Writes DIR/r2_VARIANT.urdf or .sdf: the controllers' rigid model standing on the stanchion or
floating (links with inertias, joints with limits, visual and collision shapes), each series-elastic
joint as one revolute joint with its motor and spring figures in a comment before it.
"""


from r2_drake.commands.common import add_out_argument, add_variant_argument
from r2_drake.model.export import FORMATS, write


def configure(parser) -> None:
    add_variant_argument(parser)
    parser.add_argument("--format", default="urdf", choices=FORMATS, help="file format")
    parser.add_argument("--floating", action="store_true",
                        help="no world link: rooted at r2/robot_world, for a viewer that poses "
                             "the robot from a log (default: welded upright on the stanchion)")
    add_out_argument(parser, "export")


def run(args) -> int:
    path = write(args.variant, args.format, args.out, floating=args.floating)
    print(f"wrote {path}")
    return 0
