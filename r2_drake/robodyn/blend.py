"""The one blending rule of RoboDyn's dynamics components (paper III-B, last paragraph).

Natural frequency and damping ratio, torque limits and the gravity scale all move toward their
targets by at most a user-set amount per 50 Hz step, so a soft-to-stiff, weak-to-strong or
gravity on/off change never makes the torque commands jump. One function, so the three systems
cannot drift apart in how they blend.
"""

import numpy as np


def rate_limit(current, target, max_step) -> np.ndarray:
    """Move `current` toward `target` by at most `max_step` per element (vectorised).

    Lands exactly on `target` once it is within one step, so a finished blend holds the target
    bit for bit.
    """
    current = np.asarray(current, dtype=float)
    target = np.asarray(target, dtype=float)
    max_step = np.asarray(max_step, dtype=float)
    difference = target - current
    return np.where(
        np.abs(difference) <= max_step, target, current + np.sign(difference) * max_step
    )
