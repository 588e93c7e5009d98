"""GraspLatch: a leg gripper takes hold of a handrail as its jaws close on it, and lets go as
they open: the physics of the grip, decided from the plant's own (true) quantities.

.. pydrake_system::

    name: GraspLatch
    input_ports:
    - state
    - body_poses
    output_ports:
    - latched

Every `period`, per gripper, from its jaw angle q (`jawLeft`) and the tips' and handrails'
poses:

- closure c = clip((jaw_open - q) / (jaw_open - jaw_contact), 0, 1): how far the jaws have
  closed towards the bar;
- a gripper holding no rail pulls on the nearest rail within `capture_radius` of its tip at
  c (the capture bushing, `r2_drake.model.grasp`), and on a rail it pulled before while c
  fades (the jaws opening); it locks onto that rail (the weld) once q <= latch_angle and
  the tip is within `seat_tolerance` of the rail's grasp frame;
- a gripper holding a rail lets go (the weld off, the pull at c, fading as the jaws open)
  once q > release_angle.

The decision is this system's state: per gripper [held rail, pulled rail, c] (rails by index
in the world's grasp targets, -1: none). A MultibodyPlant's weld and bushing gains are
parameters of its context that no system may write, so the station applies the state to them
between simulator steps (`Station.apply_grasps`, every RoboDyn period in the experiments).
`latched` is the grip's switch, what the robot senses of it: 1 per gripper holding a rail.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from r2_drake.plant.config import GraspLatchConfig

_HELD, _PULLED, _CLOSURE = 0, 1, 2


class GraspLatch(LeafSystem):
    def __init__(self, plant, grippers: dict[str, tuple[object, object]],
                 targets: list[tuple[object, RigidTransform]], config: GraspLatchConfig,
                 period: float):
        """grippers: tip name -> (tip body, jaw joint); targets: (body, X_BG of its grasp
        frame) in the order of the world's grasp targets."""
        super().__init__()
        config.check()
        self._config = config
        self.grippers = tuple(grippers)
        self._tips = [int(body.index()) for body, _ in grippers.values()]
        self._jaws = [joint.position_start() for _, joint in grippers.values()]
        self._targets = [(int(body.index()), X_BG) for body, X_BG in targets]
        n = len(self.grippers)
        start = np.tile([-1.0, -1.0, 0.0], n)
        self._state = self.DeclareDiscreteState(start)
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "latched", n, lambda c, o: o.SetFromVector(
                (self.decisions(c)[:, _HELD] >= 0).astype(float)),
            {self.discrete_state_ticket(self._state)})

    def decisions(self, context) -> np.ndarray:
        """Per gripper: [held rail, pulled rail, closure] (-1: none)."""
        return context.get_discrete_state(self._state).get_value().reshape(-1, 3)

    def set_held(self, context, gripper: str, target: int | None) -> None:
        """Start `gripper` holding rail `target` (None: nothing); for the station's start."""
        state = self.decisions(context).copy()
        state[self.grippers.index(gripper)] = [-1.0 if target is None else target, -1.0, 1.0]
        context.SetDiscreteState(self._state, state.reshape(-1))

    def _update(self, context, discrete_state):
        q = self._state_port.Eval(context)
        poses = self._poses_port.Eval(context)
        state = self.decisions(context).copy()
        c = self._config
        for k, (tip, jaw) in enumerate(zip(self._tips, self._jaws, strict=True)):
            closure = float(np.clip((c.jaw_open - q[jaw]) / (c.jaw_open - c.jaw_contact),
                                    0.0, 1.0))
            held, pulled = int(state[k, _HELD]), int(state[k, _PULLED])
            if held >= 0:
                if q[jaw] > c.release_angle:
                    held, pulled = -1, held
            else:
                near, distance = self._nearest(poses, tip)
                if near >= 0:
                    pulled = near
                elif closure == 0.0:
                    pulled = -1
                if near >= 0 and q[jaw] <= c.latch_angle and distance < c.seat_tolerance:
                    held, pulled = near, -1
            state[k] = [held, pulled, closure]
        discrete_state.get_mutable_vector(self._state).SetFromVector(state.reshape(-1))

    def _nearest(self, poses, tip: int) -> tuple[int, float]:
        """The rail whose grasp frame is nearest the tip, within capture_radius (-1: none)."""
        p_WT = poses[tip].translation()
        best, best_distance = -1, self._config.capture_radius
        for k, (body, X_BG) in enumerate(self._targets):
            distance = float(np.linalg.norm((poses[body] @ X_BG).translation() - p_WT))
            if distance <= best_distance:
                best, best_distance = k, distance
        return best, best_distance
