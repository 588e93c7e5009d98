"""Print the joints, actuators, springs, masses and frames of an R2 model variant."""

import json

from r2_drake.commands.common import add_variant_argument
from r2_drake.model.info import model_info


def configure(parser) -> None:
    add_variant_argument(parser)
    parser.add_argument("--rigid", action="store_true", help="the controllers' rigid model")
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")


def _table(title: str, rows: list[dict]) -> str:
    if not rows:
        return f"{title}: none\n"
    keys = list(dict.fromkeys(k for row in rows for k in row))
    cells = [[_fmt(r.get(k)) for k in keys] for r in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    header = "  ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True))
    lines = [f"{title} ({len(rows)})", header]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines) + "\n"


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return "-" if value is None else str(value)


def run(args) -> int:
    info = model_info(variant=args.variant, series_elastic=not args.rigid)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(
        f"R2 variant {info['variant']} (series_elastic={info['series_elastic']}): "
        f"{info['num_positions']} positions, {info['num_actuators']} actuators, "
        f"{len(info['springs'])} springs, {info['num_couplers']} couplers, "
        f"{info['total_mass_kg']:.3f} kg\n"
    )
    for key in ("joints", "actuators", "springs", "masses"):
        print(_table(key, info[key]))
    print(f"frames ({len(info['frames'])}): " + ", ".join(info["frames"]))
    return 0
