"""Writes the station's port table (`r2_drake.station.ports.PORTS`) into README.md and
docs/architecture.md, between their `<!-- ports:begin -->` and `<!-- ports:end -->` lines.

    PYTHONPATH=. .venv/bin/python sims/render_port_tables.py
"""

import re
from pathlib import Path

from r2_drake.station.ports import markdown_table

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = (ROOT / "README.md", ROOT / "docs" / "architecture.md")
BEGIN, END = "<!-- ports:begin -->", "<!-- ports:end -->"
SECTION = re.compile(f"{re.escape(BEGIN)}\n.*?{re.escape(END)}", re.DOTALL)


def rendered(text: str) -> str:
    """`text` with its port section replaced by the table; ValueError if it has none."""
    if not SECTION.search(text):
        raise ValueError(f"no {BEGIN} ... {END} section")
    return SECTION.sub(lambda _: f"{BEGIN}\n{markdown_table()}\n{END}", text)


if __name__ == "__main__":
    for path in DOCUMENTS:
        path.write_text(rendered(path.read_text()))
        print(f"{path}: port table written")
