"""The scripts of `sims/` as modules, for the tests that run or inspect them (`sims/` is a
folder of scripts, not a package)."""

import importlib.util
from pathlib import Path

SIMS_DIR = Path(__file__).resolve().parents[1] / "sims"


def load_sim(name: str):
    """`sims/NAME.py`, imported."""
    spec = importlib.util.spec_from_file_location(name, SIMS_DIR / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
