"""Grasps: a closing gripper pulls its tip onto a grasp target, then holds it rigidly.

Each (gripper, target) pair has, declared before Finalize:
- a capture bushing (`LinearBushingRollPitchYaw` between the tip and the target's `grasp`
  frame) whose stiffness and damping live in the context and are zero until a grasp closes:
  scaled by the jaws' closure they are the jaws drawing the tip onto the rail, a force a soft
  leg yields to, instead of an instantaneous snap;
- a weld constraint (SAP), enabled once the tip is on the grasp frame: the closed grip.
A context enables at most one target per gripper. When to pull and weld is the plant's
`GraspLatch` (`r2_drake/plant/grasp_latch.py`), applied here by `apply`.
"""

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import LinearBushingRollPitchYaw, MultibodyConstraintId

from r2_drake.errors import ConfigError

GRIPPERS = ("r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip")


@dataclasses.dataclass(frozen=True)
class CaptureGains:
    """The closing jaws' pull at full closure, per axis."""

    force_stiffness: float = 3000.0  # N/m
    force_damping: float = 300.0  # N s/m
    torque_stiffness: float = 30.0  # N m/rad
    torque_damping: float = 3.0  # N m s/rad


@dataclasses.dataclass(frozen=True)
class GraspWelds:
    welds: dict[tuple[str, str], MultibodyConstraintId]  # (gripper, target) -> constraint
    bushings: dict[tuple[str, str], LinearBushingRollPitchYaw]  # (gripper, target) -> pull
    capture: CaptureGains = CaptureGains()

    @property
    def targets(self) -> list[str]:
        return sorted({target for _, target in self.welds})

    def _check(self, gripper: str, target: str | None) -> None:
        if gripper not in GRIPPERS:
            raise ConfigError(f"gripper {gripper!r} is unknown; allowed: {list(GRIPPERS)}")
        if target is not None and (gripper, target) not in self.welds:
            raise ConfigError(f"grasp target {target!r} is unknown; allowed: {self.targets}")

    def set_grasp(self, plant, context, gripper: str, target: str | None) -> None:
        """Make `gripper` hold `target` rigidly (None: release) in `context`; any capture
        pull of this gripper ends."""
        self._check(gripper, target)
        for (g, t), weld in self.welds.items():
            if g == gripper:
                plant.SetConstraintActiveStatus(context, weld, t == target)
                self._pull(context, self.bushings[(g, t)], 0.0)

    def _pull(self, context, bushing, closure: float) -> None:
        gains = self.capture
        bushing.SetForceStiffnessConstants(context, np.full(3, closure * gains.force_stiffness))
        bushing.SetForceDampingConstants(context, np.full(3, closure * gains.force_damping))
        bushing.SetTorqueStiffnessConstants(context,
                                            np.full(3, closure * gains.torque_stiffness))
        bushing.SetTorqueDampingConstants(context, np.full(3, closure * gains.torque_damping))

    def apply(self, plant, context, gripper: str, held: str | None, pulled: str | None,
              closure: float) -> None:
        """`gripper` holding `held` (None: nothing) and pulling on `pulled` at `closure`
        (`GraspLatch`'s decision), writing only what differs from `context`'s."""
        for (g, t), weld in self.welds.items():
            if g != gripper:
                continue
            if plant.GetConstraintActiveStatus(context, weld) != (t == held):
                plant.SetConstraintActiveStatus(context, weld, t == held)
            pull = closure if (t == pulled and held is None) else 0.0
            bushing = self.bushings[(g, t)]
            if bushing.GetForceStiffnessConstants(context)[0] != pull * \
                    self.capture.force_stiffness:
                self._pull(context, bushing, pull)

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


def add_grasp_welds(plant, r2_instance, grasp_targets: dict[str, str],
                    capture: CaptureGains = CaptureGains()) -> GraspWelds:
    """Declare a capture bushing and a weld per (gripper, target); `grasp_targets` maps
    target -> model instance name of an object with a `grasp` frame (`World.grasp_targets`)."""
    welds, bushings = {}, {}
    zero = np.zeros(3)
    for gripper in GRIPPERS:
        tip = plant.GetBodyByName(gripper, r2_instance)
        for target, instance_name in grasp_targets.items():
            frame = plant.GetFrameByName("grasp", plant.GetModelInstanceByName(instance_name))
            welds[(gripper, target)] = plant.AddWeldConstraint(
                tip, RigidTransform(), frame.body(), frame.GetFixedPoseInBodyFrame()
            )
            bushings[(gripper, target)] = plant.AddForceElement(LinearBushingRollPitchYaw(
                tip.body_frame(), frame, zero, zero, zero, zero))
    return GraspWelds(welds, bushings, capture)
