"""Headless Meshcat: record a run and save it as one self-contained HTML file.

Drake's Meshcat serves on localhost only so a machine without a display or a browser can
record; `StaticHtml()` inlines the viewer's JavaScript, so the file plays back offline.
"""

import base64
import re
from html import escape
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams


def headless_meshcat() -> Meshcat:
    params = MeshcatParams()
    params.host = "localhost"
    params.port = 0  # any free port: CI and parallel runs never collide
    return Meshcat(params)


def frame_camera(meshcat: Meshcat, target, *, distance: float = 2.4) -> None:
    """Open the view on `target` [m, world] from the front-left, a little above it."""
    target = np.asarray(target, dtype=float)
    meshcat.SetCameraPose(target + distance * np.array([0.55, -0.75, 0.35]), target)


def write_html(meshcat: Meshcat, path: Path, title: str = "") -> Path:
    """The recording as one self-contained page; `title` names it in the browser's tab."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    html = meshcat.StaticHtml()
    if title:
        html = html.replace("<title>Drake MeshCat</title>",
                            f"<title>{escape(title)} (r2_drake, Drake MeshCat)</title>", 1)
    path.write_text(html, encoding="utf-8")
    return path


_PAYLOAD = re.compile(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"')


def animation_keyframes(html: str) -> int:
    """Keyframes of the recorded animation a static Meshcat page carries (0: a still page).

    The page replays msgpack-encoded viewer commands; the recording is one `set_animation`
    command whose tracks hold msgpack maps keyed "time" (fixstr 0xa4 'time')."""
    frames = 0
    for payload in _PAYLOAD.findall(html):
        data = base64.b64decode(payload)
        if b"set_animation" in data:
            frames += data.count(b"\xa4time")
    return frames


def sets_camera(html: str) -> bool:
    """Whether a static Meshcat page places its camera (`frame_camera`), not the default."""
    return any(b"/Cameras/default/rotated/<object>" in data and b"position" in data
               for data in map(base64.b64decode, _PAYLOAD.findall(html)))
