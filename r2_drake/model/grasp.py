"""Grasps as weld constraints (SAP) between a gripper tip and a grasp target's frame.

One weld per (gripper, target) pair is declared before Finalize; a context then enables at
most one target per gripper. A newly enabled weld pulls the tip onto the target frame
through SAP's constraint compliance, as a closing gripper would.
"""

import dataclasses

from pydrake.math import RigidTransform
from pydrake.multibody.tree import MultibodyConstraintId

GRIPPERS = ("r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip")


@dataclasses.dataclass(frozen=True)
class GraspWelds:
    welds: dict[tuple[str, str], MultibodyConstraintId]  # (gripper, target) -> constraint

    @property
    def targets(self) -> list[str]:
        return sorted({target for _, target in self.welds})

    def set_grasp(self, plant, context, gripper: str, target: str | None) -> None:
        """Make `gripper` hold `target` (None: release) in `context`."""
        if gripper not in GRIPPERS:
            raise ValueError(f"gripper {gripper!r} is unknown; allowed: {list(GRIPPERS)}")
        if target is not None and (gripper, target) not in self.welds:
            raise ValueError(f"grasp target {target!r} is unknown; allowed: {self.targets}")
        for (g, t), weld in self.welds.items():
            if g == gripper:
                plant.SetConstraintActiveStatus(context, weld, t == target)

    def held(self, plant, context) -> dict[str, str | None]:
        """The target each gripper holds in `context`."""
        held = dict.fromkeys(GRIPPERS)
        for (g, t), weld in self.welds.items():
            if plant.GetConstraintActiveStatus(context, weld):
                held[g] = t
        return held

    def release_all(self, plant, context) -> None:
        for gripper in GRIPPERS:
            self.set_grasp(plant, context, gripper, None)


def add_grasp_welds(plant, r2_instance, grasp_targets: dict[str, str]) -> GraspWelds:
    """Declare one weld per (gripper, target); `grasp_targets` maps target -> model instance
    name of an object with a `grasp` frame (as `World.grasp_targets`)."""
    welds = {}
    for gripper in GRIPPERS:
        tip = plant.GetBodyByName(gripper, r2_instance)
        for target, instance_name in grasp_targets.items():
            frame = plant.GetFrameByName("grasp", plant.GetModelInstanceByName(instance_name))
            welds[(gripper, target)] = plant.AddWeldConstraint(
                tip, RigidTransform(), frame.body(), frame.GetFixedPoseInBodyFrame()
            )
    return GraspWelds(welds)
