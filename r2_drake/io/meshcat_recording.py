"""Headless Meshcat: record a run and save it as one self-contained HTML file.

Drake's Meshcat serves on localhost only so a machine without a display or a browser can
record; `StaticHtml()` inlines the viewer's JavaScript, so the file plays back offline.
"""

import base64
import re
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
