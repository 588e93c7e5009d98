"""Multi-node iterative Jacobian pseudo-inverse inverse kinematics (paper, section III-A).

Several nodes (frames) are constrained at once through ONE stacked Jacobian; an ignored axis
is a removed row. Everything is expressed in the plant's world frame W, which on RoboDyn's
rigid models (`rigid_models`) IS the current base frame (the robot base or a gripper tip).

Residual of node F with target pose X_WT (rows [rx, ry, rz, x, y, z], in W):

    e_rot = log(R_WT R_WF^T)   (rotation vector, rad)     e_pos = p_WT - p_WF   (m)

With e_rot's x and y rows removed, e_rot = 0 means R_WF = Rz(theta) R_WT: the node's yaw about
W's z axis is free (likewise for the other axes). Newton step on the kept rows r:

    A = [Jr^-1(e_rot) J_w; J_v]   (rows kept),   dq = A^+ r   (damped SVD pseudo-inverse)

Jr^-1 is SO(3)'s inverse right Jacobian, so a large ignored rotation does not bend the
step. Only the free joints' columns are used; the others keep their seed values. Joint limits: a
joint on a limit that the step would push further out loses its column and the step is
recomputed for the others; each iterate is projected onto the limits (clipped), so every
iterate lies within them. The limits are the model's less `limit_margin`, or a joint's own
range in `planning_limits` (a singular posture kept at a distance: a plan never ends nearer
to it than the margin); a joint the seed has outside its planning range may stay there but
is not moved further out, so a tracker starting there does not jump. The step is capped at
`max_step` (rad) and halved along the projected path while the residual does not decrease.

Restarts: Newton from a seed far from the target can stall in a local minimum of the
residual (a joint limit, a straight knee, an elbow on the wrong side): from a fixed rest
posture the arms and legs reached fewer than 3 of 100 random reachable poses. When the
solve from the seed does not converge, it is repeated from up to `restarts` other seeds,
restart k drawn uniformly within the free joints' limits by a generator seeded with k (so
a solve is reproducible), the fixed joints kept at the seed, each capped at
`restart_iterations` (from random seeds the converging attempts took at most 28
iterations on an arm and 49 on a leg, of 150 tried). The first converged attempt is
returned, else the one from the seed (where it stalled); iterations are summed over every
attempt. A pose solved from the seed is solved exactly as without restarts; a tracker
that must stay on its branch passes restarts=0.

The result reports convergence, iterations and the residual; an unreachable target returns
converged=False with the residual where the iteration stalled (never an exception).
"""

import dataclasses
from collections.abc import Sequence

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FrameIndex, JacobianWrtVariable

from r2_drake.errors import ConfigError
from r2_drake.robodyn.validation import require_positive

AXES = ("rx", "ry", "rz", "x", "y", "z")
_MAX_HALVINGS = 20


@dataclasses.dataclass
class IkParams:
    position_tolerance: float = 1e-7  # m, largest kept position row at convergence
    rotation_tolerance: float = 1e-6  # rad, largest kept rotation row at convergence
    max_iterations: int = 100  # iteration cap (count)
    damping: float = 1e-6  # m or rad, damped pseudo-inverse factor lambda (sigma/(sigma^2+l^2))
    max_step: float = 0.5  # rad, largest joint change per iteration
    restarts: int = 40  # attempts from other seeds when the seed's does not converge (count)
    restart_iterations: int = 50  # iteration cap of each restart (count)
    # rad: planned postures kept this far inside every joint's range (0: up to its ends). A
    # drive's virtual hardstop stops its motor short of the range's ends (`hardstop_margin`),
    # so a posture planned at an end is one the joint never reaches.
    limit_margin: float = 0.0
    # rad, by joint name: [lower, upper] within the model's range for the postures IK plans,
    # in place of the range less `limit_margin`. Commands may still use the whole range.
    planning_limits: dict[str, list[float]] = dataclasses.field(default_factory=dict)

    def check(self) -> None:
        """ConfigError naming the field."""
        if not (np.isfinite(self.limit_margin) and self.limit_margin >= 0.0):
            raise ConfigError(f"limit_margin = {self.limit_margin}; allowed: finite, >= 0 (rad)")
        for name, bounds in self.planning_limits.items():
            if len(bounds) != 2 or not all(np.isfinite(bounds)) or not bounds[0] < bounds[1]:
                raise ConfigError(f"planning_limits[{name!r}] = {bounds}; expected [lower, "
                                  "upper] (rad), finite, lower < upper")
        for field in ("position_tolerance", "rotation_tolerance", "damping", "max_step"):
            require_positive(field, getattr(self, field))
        if not isinstance(self.max_iterations, int) or self.max_iterations < 1:
            raise ConfigError(f"max_iterations = {self.max_iterations!r}; allowed: int >= 1")
        if not isinstance(self.restarts, int) or self.restarts < 0:
            raise ConfigError(f"restarts = {self.restarts!r}; allowed: int >= 0")
        if not isinstance(self.restart_iterations, int) or self.restart_iterations < 1:
            raise ConfigError(f"restart_iterations = {self.restart_iterations!r}; "
                              "allowed: int >= 1")


@dataclasses.dataclass(frozen=True)
class IkNode:
    """Target pose X_WT of frame `frame` (in W = the base frame); `axes` are the rows kept
    (any of AXES; default all six)."""

    frame: str
    pose: RigidTransform
    axes: tuple[str, ...] = AXES


@dataclasses.dataclass(frozen=True)
class IkResult:
    q: np.ndarray  # rad, one per joint of `joint_names()` (the seed where nothing moved)
    converged: bool
    iterations: int  # count of Newton steps taken
    position_residual: float  # m, largest kept position row
    rotation_residual: float  # rad, largest kept rotation row
    joints_at_limit: tuple[str, ...]  # free joints on a position limit in q
    restarts: int = 0  # attempts after the one from the seed (count)


def as_node(node) -> IkNode:
    """An IkNode, or a (frame, RigidTransform[, axes]) tuple made one; ValueError when the
    pose's rotation is not a rotation matrix."""
    if isinstance(node, IkNode):
        return node
    frame, pose, *axes = node
    if not pose.rotation().IsValid():
        raise ValueError(f"Cartesian goal for frame {frame!r}: rotation\n"
                         f"{pose.rotation().matrix()}\nis not a rotation matrix (orthonormal, "
                         "determinant +1)")
    return IkNode(frame, pose, tuple(axes[0]) if axes else AXES)


def inverse_right_jacobian(e: np.ndarray) -> np.ndarray:
    """Jr^-1(e) of SO(3): d log(R exp(d)) = Jr^-1(e) d for e = log(R)."""
    theta = float(np.linalg.norm(e))
    E = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
    if theta < 1e-6:
        return np.eye(3) + 0.5 * E + E @ E / 12.0
    c = 1.0 / theta**2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    return np.eye(3) + 0.5 * E + c * E @ E


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """log(R) as a rotation vector (rad), accurate near 0 and pi."""
    cos_theta = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    theta = float(np.arccos(cos_theta))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if theta < 1e-6:
        return 0.5 * w
    if theta < np.pi - 1e-4:
        return theta / (2.0 * np.sin(theta)) * w
    # Near pi: the axis from the symmetric part, signed by the skew part.
    B = (R + R.T) / 2.0 - cos_theta * np.eye(3)
    k = int(np.argmax(np.diag(B)))
    axis = B[k] / np.sqrt(max(B[k, k], 1e-300))
    if axis @ w < 0.0:
        axis = -axis
    return theta * axis / np.linalg.norm(axis)


class InverseKinematics:
    """IK on a finalized `plant` over the joints `joint_names` (1-DOF, the q order)."""

    def __init__(self, plant: MultibodyPlant, joint_names: Sequence[str],
                 params: IkParams | None = None):
        self._params = params = params or IkParams()
        params.check()
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._names = tuple(joint_names)
        unknown = [n for n in self._names if not plant.HasJointNamed(n)]
        if unknown:
            raise ValueError(f"joint_names {unknown} are not joints of the plant")
        joints = [plant.GetJointByName(n) for n in self._names]
        if any(j.num_positions() != 1 for j in joints):
            raise ValueError("joint_names must all be one-degree-of-freedom joints")
        self._q_index = np.array([j.position_start() for j in joints], dtype=int)
        self._v_index = np.array([j.velocity_start() for j in joints], dtype=int)
        self._lower = np.array([j.position_lower_limits()[0] for j in joints])
        self._upper = np.array([j.position_upper_limits()[0] for j in joints])
        self._plan_lower, self._plan_upper = self._planning_limits(params)
        self._q_plant = plant.GetPositions(self._context).copy()

    def _planning_limits(self, params: IkParams):
        """(lower, upper): the model's limits less `limit_margin`, narrowed by
        `planning_limits`; ConfigError naming a joint that is not an IK joint, a range
        outside the model's or a margin that leaves a joint no range."""
        margin = params.limit_margin
        narrow = self._upper - self._lower <= 2.0 * margin
        if narrow.any():
            name = self._names[int(np.flatnonzero(narrow)[0])]
            raise ConfigError(f"limit_margin = {margin} rad leaves {name} no range")
        lower, upper = self._lower + margin, self._upper - margin
        for name, (low, high) in params.planning_limits.items():
            if name not in self._names:
                raise ConfigError(f"planning_limits[{name!r}]: not a joint of the model; "
                                  f"allowed: {list(self._names)}")
            i = self._names.index(name)
            if low < self._lower[i] or high > self._upper[i]:
                raise ConfigError(f"planning_limits[{name!r}] = {[low, high]} rad: outside "
                                  f"the joint's range [{self._lower[i]:.6g}, "
                                  f"{self._upper[i]:.6g}] rad")
            lower[i], upper[i] = low, high
        return lower, upper

    def _limits_from(self, seed: np.ndarray):
        """(lower, upper) of one Newton run from `seed` (within the model's limits): the
        planning limits, widened to the seed where it lies outside them."""
        return np.minimum(self._plan_lower, seed), np.maximum(self._plan_upper, seed)

    def joint_names(self) -> tuple[str, ...]:
        return self._names

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) position limits (rad) in `joint_names()` order."""
        return self._lower.copy(), self._upper.copy()

    def frame_names(self) -> set[str]:
        return {self._plant.get_frame(FrameIndex(i)).name()
                for i in range(self._plant.num_frames())}

    def free_indices(self, free_joints: Sequence[str] | None) -> np.ndarray:
        """Indices (in `joint_names()`) of `free_joints`; None = every joint."""
        if free_joints is None:
            return np.arange(len(self._names))
        unknown = [n for n in free_joints if n not in self._names]
        if unknown:
            raise ValueError(f"free_joints {unknown} are not IK joints; allowed: {self._names}")
        return np.array([self._names.index(n) for n in free_joints], dtype=int)

    def set_positions(self, q: np.ndarray) -> None:
        """Poses the internal context at q (joint_names order)."""
        self._q_plant[self._q_index] = q
        self._plant.SetPositions(self._context, self._q_plant)

    def frame_pose(self, q: np.ndarray, frame: str) -> RigidTransform:
        """X_WF at q (forward kinematics)."""
        self.set_positions(q)
        return self._plant.GetFrameByName(frame).CalcPoseInWorld(self._context)

    def node_rows(self, nodes: Sequence[IkNode], columns: np.ndarray):
        """At the posed context: residual rows r, Jacobian A (kept rows x columns) and the
        rotation mask of each row, for the stacked `nodes`."""
        residuals, jacobians, rotation = [], [], []
        world = self._plant.world_frame()
        for node in nodes:
            frame = self._plant.GetFrameByName(node.frame)
            X_WF = frame.CalcPoseInWorld(self._context)
            e_rot = rotation_vector(node.pose.rotation().matrix() @ X_WF.rotation().matrix().T)
            e = np.concatenate([e_rot, node.pose.translation() - X_WF.translation()])
            J = self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world
            )[:, self._v_index[columns]]
            J[:3] = inverse_right_jacobian(e_rot) @ J[:3]
            rows = [AXES.index(a) for a in node.axes]
            residuals.append(e[rows])
            jacobians.append(J[rows])
            rotation.append(np.array(rows) < 3)
        return np.concatenate(residuals), np.vstack(jacobians), np.concatenate(rotation)

    def joint_rates(self, q, nodes: Sequence[IkNode], V, A_desired,
                    free_joints: Sequence[str] | None = None):
        """Joint velocity and acceleration (free joints; zero for the others) that realise
        the nodes' spatial velocities V[k] = [w; v] and accelerations A_desired[k] (in W, on
        the kept rows): v = J^+ V, a = J^+ (A - Jdot v), J the stacked kept rows at q."""
        columns = self.free_indices(free_joints)
        self.set_positions(q)
        world = self._plant.world_frame()
        jacobians, targets = [], []
        for node, Vk in zip(nodes, V, strict=True):
            frame = self._plant.GetFrameByName(node.frame)
            J = self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world
            )[:, self._v_index[columns]]
            rows = [AXES.index(a) for a in node.axes]
            jacobians.append(J[rows])
            targets.append(np.asarray(Vk)[rows])
        J = np.vstack(jacobians)
        v = np.zeros(len(self._names))
        v[columns] = self.damped_pinv_solve(J, np.concatenate(targets))
        v_plant = np.zeros(self._plant.num_velocities())
        v_plant[self._v_index] = v
        self._plant.SetVelocities(self._context, v_plant)
        bias = []
        for node in nodes:
            frame = self._plant.GetFrameByName(node.frame)
            Ab = self._plant.CalcBiasSpatialAcceleration(
                self._context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world
            ).get_coeffs()
            bias.append(Ab[[AXES.index(a) for a in node.axes]])
        self._plant.SetVelocities(self._context, np.zeros_like(v_plant))
        rows_A = [np.asarray(Ak)[[AXES.index(a) for a in n.axes]]
                  for n, Ak in zip(nodes, A_desired, strict=True)]
        a = np.zeros(len(self._names))
        a[columns] = self.damped_pinv_solve(J, np.concatenate(rows_A) - np.concatenate(bias))
        return v, a

    def damped_pinv_solve(self, A: np.ndarray, r: np.ndarray) -> np.ndarray:
        """x = A^+ r with the damped SVD pseudo-inverse."""
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        return Vt.T @ ((s / (s**2 + self._params.damping**2)) * (U.T @ r))

    def _residual_norms(self, r, rotation):
        rot = float(np.max(np.abs(r[rotation]), initial=0.0))
        pos = float(np.max(np.abs(r[~rotation]), initial=0.0))
        return pos, rot

    def _step(self, q, A, r, columns, limits):
        """The capped pseudo-inverse step; a joint on a limit that the step would push
        further out loses its column and the step is recomputed for the others."""
        lower, upper = limits
        dq = np.zeros(q.size)
        active = np.ones(columns.size, dtype=bool)
        at_lower = q[columns] <= lower[columns]
        at_upper = q[columns] >= upper[columns]
        while active.any():
            step = np.zeros(columns.size)
            step[active] = self.damped_pinv_solve(A[:, active], r)
            pushing = active & ((at_lower & (step < 0.0)) | (at_upper & (step > 0.0)))
            if not pushing.any():
                break
            active &= ~pushing
        else:
            return dq
        biggest = np.max(np.abs(step), initial=0.0)
        if biggest > self._params.max_step:
            step *= self._params.max_step / biggest
        dq[columns] = step
        return dq

    def solve(self, q_seed, nodes: Sequence[IkNode],
              free_joints: Sequence[str] | None = None, *,
              restarts: int | None = None) -> IkResult:
        """Moves `free_joints` (default all) from `q_seed` until every node's kept rows are
        within tolerance, or the iteration cap is reached; then from up to `restarts`
        (default: the params') other seeds (module docstring)."""
        restarts = self._params.restarts if restarts is None else restarts
        columns = self.free_indices(free_joints)
        q_seed = np.clip(np.asarray(q_seed, dtype=float), self._lower, self._upper)
        first = result = self._newton(q_seed, nodes, columns, self._params.max_iterations)
        iterations, k = first.iterations, 0
        lower = np.maximum(self._plan_lower[columns], -np.pi)
        upper = np.minimum(self._plan_upper[columns], np.pi)
        while not result.converged and k < restarts:
            k += 1
            seed = q_seed.copy()
            seed[columns] = np.random.default_rng(k).uniform(lower, upper)
            result = self._newton(seed, nodes, columns, self._params.restart_iterations)
            iterations += result.iterations
        return dataclasses.replace(result if result.converged else first,
                                   iterations=iterations, restarts=k)

    def _newton(self, q, nodes, columns, max_iterations) -> IkResult:
        """The damped Newton iteration from q (within the limits) on the free `columns`."""
        p = self._params
        limits = self._limits_from(q)
        self.set_positions(q)
        r, A, rotation = self.node_rows(nodes, columns)
        iterations = 0
        while True:
            pos, rot = self._residual_norms(r, rotation)
            converged = pos <= p.position_tolerance and rot <= p.rotation_tolerance
            if converged or iterations >= max_iterations:
                break
            iterations += 1
            dq = self._step(q, A, r, columns, limits)
            cost = r @ r
            for _ in range(_MAX_HALVINGS):
                q_new = np.clip(q + dq, *limits)  # the projected path
                self.set_positions(q_new)
                r_new, A_new, _ = self.node_rows(nodes, columns)
                if r_new @ r_new < cost:
                    break
                dq = 0.5 * dq
            else:
                break  # no descent along the step: stalled (unreachable or singular)
            q = q_new
            r, A = r_new, A_new
        at_limit = [self._names[i] for i in columns
                    if q[i] <= limits[0][i] or q[i] >= limits[1][i]]
        return IkResult(q, converged, iterations, pos, rot, tuple(at_limit))
