"""CameraFrames: the climb's reader of the end-effector cameras (`end_effector_camera`).

The station's output holds each camera's latest frame; the supervisor runs at RoboDyn's rate,
faster than the camera, so `observe` (every period) keeps each new frame (a new capture time)
and a reading averages the frames a still tip took: the translation is the mean of the
frames', the rotation the newest frame's.
"""

import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix

from r2_drake.plant.end_effector_camera import FIELDS

_KEPT = 64  # frames kept per camera (3 s at 20 Hz; a reading averages at most 40)


@dataclasses.dataclass(frozen=True)
class Frame:
    captured: float  # s
    target: int  # index of the handrail in the world's grasp targets
    X_TG: RigidTransform  # the handrail's grasp frame in the tip frame, as seen


class CameraFrames:
    def __init__(self, robot):
        self._robot = robot
        columns = robot.station.columns("end_effector_camera")
        self._tips = list(dict.fromkeys(name.rsplit("/", 1)[0] for name in columns))
        self._frames: dict[str, list[Frame]] = {tip: [] for tip in self._tips}

    def observe(self) -> None:
        """Keeps each camera's frame if it is new and shows a handrail."""
        values = self._robot.read("end_effector_camera").reshape(len(self._tips), len(FIELDS))
        for tip, frame in zip(self._tips, values, strict=True):
            fields = dict(zip(FIELDS, frame, strict=True))
            kept = self._frames[tip]
            if fields["valid"] != 1.0 or (kept and kept[-1].captured >= fields["captured"]):
                continue
            q = Quaternion(w=fields["qw"], x=fields["qx"], y=fields["qy"], z=fields["qz"])
            kept.append(Frame(fields["captured"], int(fields["target"]), RigidTransform(
                RotationMatrix(q), [fields["x"], fields["y"], fields["z"]])))
            del kept[:-_KEPT]

    def since(self, tip: str, start: float) -> list[Frame]:
        """The frames of `tip`'s camera captured at or after `start` [s]."""
        return [f for f in self._frames[tip] if f.captured >= start - 1e-9]

    @staticmethod
    def reading(frames: list[Frame]) -> RigidTransform:
        """X_TG averaged over `frames` (translation: mean; rotation: the newest's)."""
        translation = np.mean([f.X_TG.translation() for f in frames], axis=0)
        return RigidTransform(frames[-1].X_TG.rotation(), translation)
