"""EndEffectorCamera: the camera in each leg gripper, seeing the handrail it is to grasp.

.. pydrake_system::

    name: EndEffectorCamera
    input_ports:
    - body_poses
    output_ports:
    - frames

Every 1 / frame_rate each camera takes a frame: among the grasp targets whose `grasp` frame
lies within `range` of its tip and inside its view cone (half-angle `field_of_view` about the
tip's +z axis, the direction a gripper closes onto a bar, from the camera `setback` behind the
tip, so a bar in the closed jaws is in view), the nearest, reported as its pose
in the tip frame, X_TG, off by the camera's `bias` and each frame's own noise (seeded, a new
draw every frame). A frame is output `latency` after its capture. Per camera the output holds
`FIELDS`: the translation [m], the rotation as a unit quaternion, the target's index in the
world's grasp targets (a recognised handrail), `valid` (1: a handrail in view; 0: none, every
other field 0) and the capture time [s]. This is the only way the controllers learn where a
handrail is: the poses of the world are the plant's truth.
"""

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import LeafSystem

from r2_drake.plant.config import CameraConfig
from r2_drake.plant.sensor_noise import NoiseStream

FIELDS = ("x", "y", "z", "qw", "qx", "qy", "qz", "target", "valid", "captured")
_STREAM = 9  # the camera's noise stream ids start here (the drives' sensors use lower ones)


class EndEffectorCamera(LeafSystem):
    def __init__(self, plant, tips: dict[str, object], targets: list[tuple[object, object]],
                 config: CameraConfig, seed: int):
        """tips: camera name -> the tip body; targets: (body, X_BG of its grasp frame) in the
        order of the world's grasp targets."""
        super().__init__()
        config.check()
        self._config = config
        self._tips = [int(body.index()) for body in tips.values()]
        self._targets = [(int(body.index()), X_BG) for body, X_BG in targets]
        self._bias = np.asarray(config.bias, dtype=float)
        self._cos_view = np.cos(config.field_of_view)
        n, m = len(self._tips), len(FIELDS)
        self._depth = round(config.latency * config.frame_rate) + 1  # frames held
        period = 1.0 / config.frame_rate
        self._noise = [NoiseStream(self, [config.noise] * 3 + [config.rotation_noise] * 3,
                                   seed=seed, stream=_STREAM + k, period=period)
                       for k in range(n)]
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._buffer = self.DeclareDiscreteState(self._depth * n * m)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._capture)
        self.DeclareVectorOutputPort(
            "frames", n * m, lambda c, o: o.SetFromVector(self._held(c)[:n * m]),
            {self.discrete_state_ticket(self._buffer)})
        self.columns = tuple(f"{name}/{field}" for name in tips for field in FIELDS)

    def _held(self, context) -> np.ndarray:
        return context.get_discrete_state(self._buffer).get_value()

    def _capture(self, context, discrete_state):
        poses = self._poses_port.Eval(context)
        frames = np.concatenate([self._frame(poses, tip, noise.sample(context),
                                             context.get_time())
                                 for tip, noise in zip(self._tips, self._noise, strict=True)])
        held = self._held(context)
        size = frames.size
        discrete_state.get_mutable_vector(self._buffer).SetFromVector(
            np.concatenate([held[size:], frames]))

    def _frame(self, poses, tip: int, noise: np.ndarray, t: float) -> np.ndarray:
        X_TW = poses[tip].inverse()
        best, best_distance = None, np.inf
        for k, (body, X_BG) in enumerate(self._targets):
            X_TG = X_TW @ poses[body] @ X_BG
            p = X_TG.translation()
            distance = float(np.linalg.norm(p))
            seen = p + [0.0, 0.0, self._config.setback]  # from the camera
            if distance <= self._config.range and distance < best_distance and \
                    seen[2] >= self._cos_view * np.linalg.norm(seen):
                best, best_distance = (k, X_TG), distance
        if best is None:
            return np.zeros(len(FIELDS))
        k, X_TG = best
        rotation = X_TG.rotation() @ RollPitchYaw(noise[3:]).ToRotationMatrix()
        q: Quaternion = rotation.ToQuaternion()
        p = X_TG.translation() + self._bias + noise[:3]
        return np.array([*p, q.w(), q.x(), q.y(), q.z(), float(k), 1.0, t])
