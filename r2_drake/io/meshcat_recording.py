"""Headless Meshcat: record a run and save it as one self-contained HTML file.

Drake's Meshcat serves on localhost only so a machine without a display or a browser can
record; `StaticHtml()` inlines the viewer's JavaScript, so the file plays back offline.
"""

from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatParams


def headless_meshcat() -> Meshcat:
    params = MeshcatParams()
    params.host = "localhost"
    params.port = 0  # any free port: CI and parallel runs never collide
    return Meshcat(params)


def write_html(meshcat: Meshcat, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path
