"""Write an R2 variant as a URDF or SDFormat file for other tools (RViz, Foxglove, MuJoCo).

Writes DIR/r2_VARIANT.urdf or .sdf: the controllers' rigid model standing on the stanchion or
floating (links with inertias, joints with limits, visual and collision shapes), each series-elastic
joint as one revolute joint with its motor and spring figures in a comment before it.
"""

from pathlib import Path

from r2_drake.model.export import FORMATS, write
from r2_drake.model.variants import VARIANTS


def configure(parser) -> None:
    parser.add_argument("--variant", default="full", choices=VARIANTS,
                        help="robot variant (default full)")
    parser.add_argument("--format", default="urdf", choices=FORMATS,
                        help="file format (default urdf)")
    parser.add_argument("--floating", action="store_true",
                        help="no world link: rooted at r2/robot_world, for a viewer that poses "
                             "the robot from a log (default: welded upright on the stanchion)")
    parser.add_argument("--out", type=Path, required=True, help="output directory (created)")


def run(args) -> int:
    path = write(args.variant, args.format, args.out, floating=args.floating)
    print(f"wrote {path}")
    return 0
