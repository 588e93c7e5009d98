"""Gravity modes: Earth, zero (on orbit), and ARGOS (Earth gravity, weight offloaded)."""

import numpy as np

from r2_drake.errors import ConfigError

GRAVITY_MODES = ("earth", "zero", "argos")
EARTH_GRAVITY = np.array([0.0, 0.0, -9.81])  # m/s^2


def set_gravity_mode(plant, mode: str) -> None:
    """Set the plant's gravity field; "argos" keeps Earth's (pair it with ArgosOffload)."""
    if mode not in GRAVITY_MODES:
        raise ConfigError(f"gravity mode {mode!r} is unknown; allowed: {list(GRAVITY_MODES)}")
    g = np.zeros(3) if mode == "zero" else EARTH_GRAVITY
    plant.mutable_gravity_field().set_gravity_vector(g)
