"""The climb's start: the posture it starts in, and the check that the run of handrails is
within the legs' reach, both by RoboDyn's IK on the operator's map before anything moves.
`climb` is the `ClimbScript` (its params, map, robot and leg helpers)."""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from r2_drake.errors import ConfigError
from r2_drake.experiments.climb_params import LEGS
from r2_drake.model.builder import X_WORLD_ROBOT_BASE
from r2_drake.robodyn.kinematics.inverse_kinematics import IkNode
from r2_drake.station import StationConfig


def start_posture(climb, config: StationConfig) -> dict[str, float]:
    """The start posture (link angles by joint): the base gripper on its rail, the free leg
    hovering beside it, the pelvis at `pelvis_start`, the upper body as the config stows it.
    ValueError, before anything moves, if no posture reaches it or the run's rails are out
    of the legs' reach (`check_reachable`)."""
    p = climb.params
    X_WB = climb.map[config.robot.initial_grasp]
    ik = climb.robot.inverse_kinematics(climb.base)
    names = climb.robot.joint_names()
    # The legs from a bent-knee seed; every other joint (the stowed upper body) as the
    # config has it, and left there: only the legs are free.
    stowed = config.robot.initial_posture
    seed = np.array([stowed.get(n, 0.5 if n.startswith(LEGS) and
                                n.endswith(("joint3", "joint5")) else 0.0) for n in names])
    X_Wr = RigidTransform(p.pelvis_start) @ X_WORLD_ROBOT_BASE
    free = climb.joints(LEGS[0]) + climb.joints(LEGS[1])
    # Seeded from the posture over the first handrail, so that the first reach stays in
    # the same branch of the leg's inverse kinematics (the Jacobian IK is local).
    first = RigidTransform([0.0, 0.0, p.approach_height]) @ climb.map["handrail_1"]
    hover = RigidTransform(p.hover_start) @ X_WB
    for X_WT in (first, hover):
        result = ik.solve(seed, [IkNode("r2/robot_base", X_WB.inverse() @ X_Wr),
                                 IkNode(climb.tip(LEGS[1]), X_WB.inverse() @ X_WT)],
                          free_joints=free)
        seed = result.q
    if not result.converged:
        raise ConfigError(f"pelvis_start {p.pelvis_start} / hover_start {p.hover_start}: "
                          f"no posture reaches them (residual {result.position_residual:.3g}"
                          " m); choose closer values")
    check_reachable(climb, result.q)
    posture = dict(stowed) | {n: float(q) for n, q in zip(names, result.q, strict=True)
                              if n.startswith(LEGS) and "gripper" not in n}
    return posture


def check_reachable(climb, q: np.ndarray) -> None:
    """Refuses, before anything moves, a run of handrails the legs cannot reach: for each
    step, RoboDyn's IK from the base rail (the map's place) must put the reaching tip on
    its approach pose over the next rail with the pelvis where the climb will put it."""
    p = climb.params
    approach = RigidTransform([0.0, 0.0, p.approach_height])
    free = climb.joints(LEGS[0]) + climb.joints(LEGS[1])
    for k in range(1, p.steps + 1):
        reaching, base = LEGS[k % 2], LEGS[(k + 1) % 2]
        rail, held = f"handrail_{k}", f"handrail_{k - 1}"
        X_WH = climb.map[held]
        X_Wr, _ = pelvis_target(climb, X_WH, held, rail)
        nodes = [IkNode(climb.tip(reaching), X_WH.inverse() @ approach @ climb.map[rail]),
                 IkNode("r2/robot_base", X_WH.inverse() @ X_Wr @ X_WORLD_ROBOT_BASE)]
        result = climb.robot.inverse_kinematics(climb.tip(base)).solve(q, nodes,
                                                                     free_joints=free)
        if not result.converged:
            place = np.round(climb.map[rail].translation(), 3).tolist()
            raise ConfigError(
                f"world.handrails[{k}] ({rail}, its grasp point at {place} m): {reaching} "
                f"cannot reach it from {held} (IK residual {result.position_residual:.3g}"
                " m); place it closer, or climb fewer steps")
        q = result.q


def pelvis_target(climb, X_WB: RigidTransform, held: str, rail: str):
    """(X_W of `r2/robot_world` where the climb puts the pelvis for the step from `held` to
    `rail`, the run's horizontal unit direction d): `pelvis_ahead` along d from the base
    (`X_WB`, on `held`), beside the run's line by `pelvis_start`'s y, at its height above
    the start rail plus the held rail's rise, facing along d. On a straight run along world x
    this is [base x + pelvis_ahead, pelvis_start y, pelvis_start z], unrotated."""
    p = climb.params
    X_WH, X_WN = climb.map[held], climb.map[rail]
    d = X_WN.translation() - X_WH.translation()
    d[2] = 0.0
    d = d / np.linalg.norm(d)
    rise = X_WH.translation()[2] - climb.map[climb.start_rail].translation()[2]
    position = [X_WB.translation()[0] + p.pelvis_ahead * d[0],
                p.pelvis_start[1] + X_WH.translation()[1] + p.pelvis_ahead * d[1],
                p.pelvis_start[2] + rise]
    return RigidTransform(RotationMatrix.MakeZRotation(np.arctan2(d[1], d[0])), position), d
