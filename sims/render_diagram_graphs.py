"""Write the Graphviz graph of each station config's built diagram beside it in diagrams/.

`python sims/render_diagram_graphs.py` writes diagrams/<config>.dot for climb, draw and
interact, and diagrams/<config>.svg where Graphviz's `dot` is installed (`apt-get install
graphviz`).
"""

import shutil
import subprocess

from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.station import build_station, load_station_config

CONFIGS = ("climb.yaml", "draw.yaml", "interact.yaml")


def main() -> None:
    for name in CONFIGS:
        _, station = build_station(load_station_config(name))
        diagram = station.diagram  # the station itself, not the root that holds it
        path = DIAGRAMS_DIR / name.replace(".yaml", ".dot")
        path.write_text(diagram.GetGraphvizString(max_depth=1), encoding="utf-8")
        print(f"wrote {path} ({len(diagram.GetSystems())} systems)")
        if shutil.which("dot"):
            svg = path.with_suffix(".svg")
            subprocess.run(["dot", "-Tsvg", str(path), "-o", str(svg)], check=True)
            print(f"wrote {svg}")


if __name__ == "__main__":
    main()
