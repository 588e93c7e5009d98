"""Parameter and input checks shared by the RoboDyn systems: refuse, naming the field."""

import numpy as np

from r2_drake.errors import ConfigError


def require_finite(field: str, value) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ConfigError(f"{field} = {value!r}; must be finite")
    return array


def require_positive(field: str, value) -> np.ndarray:
    array = require_finite(field, value)
    if np.any(array <= 0):
        raise ConfigError(f"{field} = {value!r}; must be > 0")
    return array


def require_in_range(field: str, value, lower: float, upper: float) -> np.ndarray:
    array = require_finite(field, value)
    if np.any(array < lower) or np.any(array > upper):
        raise ConfigError(f"{field} = {value!r}; allowed range [{lower}, {upper}]")
    return array


def per_joint(field: str, value, num_joints: int) -> np.ndarray:
    """`value` as one float per joint: a list of one (shared) or of `num_joints` entries."""
    array = require_finite(field, value).reshape(-1)
    if array.size == 1:
        return np.full(num_joints, array[0])
    if array.size != num_joints:
        raise ConfigError(
            f"{field} has {array.size} entries; give 1 (shared) or {num_joints} (one per joint)"
        )
    return array
