"""Which parts of R2 each model variant holds, and how the hands are coupled or welded."""

import re

from r2_drake.errors import ConfigError
from r2_drake.model.description import RobotDescription

VARIANTS = ("full", "no_hands", "legs")

# The real hand drives 12 joints per hand; these follow their driver 1:1 (coupler constraints).
# Each gripper's single motor drives jawLeft; jawRight and the drive link follow it.
_COUPLED_SUFFIXES = {
    "hand/index/distal": "hand/index/medial",
    "hand/middle/distal": "hand/middle/medial",
    "hand/ringlittle/ringMedial": "hand/ringlittle/ring",
    "hand/ringlittle/ringDistal": "hand/ringlittle/ring",
    "hand/ringlittle/littleMedial": "hand/ringlittle/little",
    "hand/ringlittle/littleDistal": "hand/ringlittle/little",
    "gripper/jawRight": "gripper/jawLeft",
    "gripper/joint0": "gripper/jawLeft",
}
_LIMB = re.compile(r"^(r2/(?:left|right)_(?:arm|leg))/(.*)$")

# Relaxed hand for `no_hands` (rad): fingers slightly flexed, yaw and roll joints centred.
RELAXED_FLEXION = 0.25
_FLEXION = re.compile(
    r".*/(proximal|medial|distal|ringMedial|ringDistal|littleMedial|littleDistal)$"
)

# The waist and everything above it is cut off for the `legs` variant.
_UPPER_BODY_JOINTS = frozenset({"r2/fixed/robot_base/waist_mass", "r2/waist/joint0"})
ROOT_LINK = "r2/robot_world"


def check_variant(variant: str) -> None:
    if variant not in VARIANTS:
        raise ConfigError(f"variant {variant!r} is unknown; allowed: {list(VARIANTS)}")


def links_of(description: RobotDescription, variant: str) -> list[str]:
    check_variant(variant)
    stop = _UPPER_BODY_JOINTS if variant == "legs" else frozenset()
    return description.subtree(ROOT_LINK, stop_at_joints=stop)


def is_hand_joint(joint_name: str) -> bool:
    return "/hand/" in joint_name


def welded_angle(joint_name: str, variant: str) -> float | None:
    """The angle a revolute joint is welded at in this variant, or None if it stays a joint."""
    if variant == "no_hands" and is_hand_joint(joint_name):
        return RELAXED_FLEXION if _FLEXION.match(joint_name) else 0.0
    return None


def coupled_driver(joint_name: str) -> str | None:
    """The joint that `joint_name` follows 1:1, or None if it is driven itself."""
    match = _LIMB.match(joint_name)
    if not match or match.group(2) not in _COUPLED_SUFFIXES:
        return None
    return f"{match.group(1)}/{_COUPLED_SUFFIXES[match.group(2)]}"
