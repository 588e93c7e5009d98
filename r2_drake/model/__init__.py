"""Building R2's MultibodyPlant: `add_r2`, and link-side posture helpers."""

from r2_drake.model.builder import add_r2
from r2_drake.model.posture import set_link_angles

__all__ = ["add_r2", "set_link_angles"]
