"""Cartesian trajectory of one node (frame F in the world W): seven synchronised 1-D
trajectories on the joint generators (paper, section III-A).

The seven components are the position p_WF (m, 3) and the orientation quaternion
q_WF = (w, x, y, z) (4). They are planned as one synchronised 7-joint problem by
`plan_joint_trajectory`, so position and orientation start and finish together; each
sample's quaternion c(t) is then normalised, n = c/|c|, which is the paper's "the
quaternion must be normalized" when each point is produced. The goal quaternion's sign is
chosen so that q0 . qf >= 0 (the short way round).

Derived rates, consistent with the normalised quaternion (Hamilton product, world-frame
angular velocity, q_dot = 1/2 (0, w) * q):

    r = |c|,  r' = n.c',  n' = (c' - n r') / r,  n'' = (c'' - 2 n' r' - n r'') / r,
    r'' = n'.c' + n.c'',  w_WF = 2 vec(n' * conj(n)),  alpha_WF = 2 vec(n'' * conj(n)).

Units: linear limits in m/s, m/s^2; quaternion limits per quaternion component, in 1/s and
1/s^2 (for a unit quaternion |w| = 2 |q_dot|, so a rotation rate of w rad/s needs a
component rate of up to w/2 1/s). Velocities are `SpatialVelocity` V_WF (w in rad/s,
v of F's origin in m/s) and `SpatialAcceleration` A_WF, both expressed in W.

Nonzero boundary velocities/accelerations are accepted only with
`under_cartesian_control=True`: a node coming from joint control must first stop (its
Cartesian rates then start at zero), because a smooth Cartesian transition does not
guarantee a smooth joint transition. Boundary rates must also keep the quaternion path
clear of zero (checked at planning on a grid, |c| >= MIN_QUATERNION_NORM). Note that an
angular velocity w alone implies the quaternion acceleration -|w|^2/4 q, which must lie
within a_max_quaternion too.
"""

import typing

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialAcceleration, SpatialVelocity

from r2_drake.robodyn.kinematics.generators.interface import (
    JointTrajectory,
    joint_vector,
    positive_limit,
)
from r2_drake.robodyn.kinematics.generators.planner import plan_joint_trajectory

# Smallest |c| allowed on the (unnormalised) quaternion path, checked on this many samples.
MIN_QUATERNION_NORM = 0.5
NORM_CHECK_SAMPLES = 129
COMPONENTS = ("x", "y", "z", "qw", "qx", "qy", "qz")


class CartesianSample(typing.NamedTuple):
    pose: RigidTransform  # X_WF
    velocity: SpatialVelocity  # V_WF, expressed in W
    acceleration: SpatialAcceleration  # A_WF, expressed in W


def _multiply(a, b):
    """Hamilton product of quaternions (w, x, y, z)."""
    w1, v1, w2, v2 = a[0], a[1:], b[0], b[1:]
    return np.concatenate(([w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)))


def _conjugate(q):
    return np.concatenate((q[:1], -q[1:]))


def _pure(vector):
    return np.concatenate(([0.0], vector))


class CartesianTrajectory:
    """One node's pose trajectory; build it with `plan_cartesian_trajectory`."""

    def __init__(self, components: JointTrajectory):
        self._components = components

    @property
    def duration(self) -> float:
        """Time (s) from the initial to the final pose."""
        return self._components.duration

    def quaternion(self, t: float) -> np.ndarray:
        """The unit quaternion q_WF (w, x, y, z) at time t (s)."""
        c = self._components.sample(t)[0][3:]
        return c / np.linalg.norm(c)

    def sample(self, t: float) -> CartesianSample:
        """Pose, spatial velocity and spatial acceleration at time t (s). Outside
        [0, duration] as `JointTrajectory.sample`: before, the start; after, a hold."""
        x, xd, xdd = self._components.sample(t)
        c, cd, cdd = x[3:], xd[3:], xdd[3:]
        r = np.linalg.norm(c)
        n = c / r
        rd = n @ cd
        nd = (cd - n * rd) / r
        rdd = nd @ cd + n @ cdd
        ndd = (cdd - 2.0 * nd * rd - n * rdd) / r
        n_conj = _conjugate(n)
        w = 2.0 * _multiply(nd, n_conj)[1:]
        alpha = 2.0 * _multiply(ndd, n_conj)[1:]
        pose = RigidTransform(RotationMatrix(Quaternion(n)), x[:3])
        return CartesianSample(
            pose, SpatialVelocity(w=w, v=xd[:3]), SpatialAcceleration(alpha, xdd[:3])
        )


def _spatial(name, value):
    """A 6-vector [rotational; translational] from None, a Drake spatial vector or a list."""
    if value is None:
        return np.zeros(6)
    if isinstance(value, SpatialVelocity | SpatialAcceleration):
        value = value.get_coeffs()
    return joint_vector(name, value, 6)


def plan_cartesian_trajectory(
    X0: RigidTransform,
    Xf: RigidTransform,
    *,
    v_max_linear,
    a_max_linear,
    v_max_quaternion,
    a_max_quaternion,
    V0=None,
    A0=None,
    Vf=None,
    Af=None,
    duration=None,
    under_cartesian_control=False,
    generator="trapezoid",
    j_max=None,
) -> CartesianTrajectory:
    """Plans node F from pose X0 = X_WF(0) to Xf = X_WF(T).

    Args:
      X0, Xf: initial and goal poses (RigidTransform).
      v_max_linear, a_max_linear: position limits per axis (m/s, m/s^2; scalar or 3).
      v_max_quaternion, a_max_quaternion: quaternion-component limits (1/s, 1/s^2;
        scalar or 4).
      V0, Vf: boundary spatial velocities (SpatialVelocity or [w, v], rad/s and m/s,
        in W); A0, Af: boundary spatial accelerations (SpatialAcceleration or
        [alpha, a], rad/s^2 and m/s^2). Nonzero only if `under_cartesian_control`.
      duration: desired duration (s), met unless the limits need longer.
      generator, j_max: as `plan_joint_trajectory` (j_max scalar or 7, per component).

    Raises:
      ValueError naming the field, its value and the allowed range.
    """
    for name, pose in (("X0", X0), ("Xf", Xf)):
        if not isinstance(pose, RigidTransform):
            raise ValueError(f"{name} = {pose!r} must be a pydrake RigidTransform")
    rates = _boundary_rates(V0, A0, Vf, Af, under_cartesian_control)
    v_max, a_max = _component_limits(v_max_linear, a_max_linear, v_max_quaternion,
                                      a_max_quaternion)
    components = _plan_components(X0, Xf, rates, v_max, a_max, duration=duration,
                                  generator=generator, j_max=j_max)
    _check_quaternion_clear_of_zero(components)
    return CartesianTrajectory(components)


def _component_limits(v_max_linear, a_max_linear, v_max_quaternion, a_max_quaternion):
    """The seven components' velocity and acceleration limits (position, then quaternion),
    each checked under its own name."""
    limits = {name: positive_limit(name, value, size) for name, value, size in (
        ("v_max_linear", v_max_linear, 3),
        ("a_max_linear", a_max_linear, 3),
        ("v_max_quaternion", v_max_quaternion, 4),
        ("a_max_quaternion", a_max_quaternion, 4),
    )}
    return (np.concatenate((limits["v_max_linear"], limits["v_max_quaternion"])),
            np.concatenate((limits["a_max_linear"], limits["a_max_quaternion"])))


def _plan_components(X0, Xf, rates, v_max, a_max, **planner) -> JointTrajectory:
    """The seven components as one synchronised joint problem, so that position and
    orientation start and finish together; a planner error names the components."""
    (c0, cd0, cdd0, v0, a0), (cf, cdf, cddf, vf, af) = _quaternion_ends(X0, Xf, rates)
    try:
        return plan_joint_trajectory(
            np.concatenate((X0.translation(), c0)),
            np.concatenate((Xf.translation(), cf)),
            v_max=v_max,
            a_max=a_max,
            v0=np.concatenate((v0, cd0)),
            a0=np.concatenate((a0, cdd0)),
            vf=np.concatenate((vf, cdf)),
            af=np.concatenate((af, cddf)),
            **planner,
        )
    except ValueError as error:
        raise ValueError(
            f"Cartesian components {list(COMPONENTS)} (indices 0-6): {error}"
        ) from None


def _boundary_rates(V0, A0, Vf, Af, under_cartesian_control) -> dict[str, np.ndarray]:
    """The four boundary rates as 6-vectors, all zero unless the node is already under
    Cartesian control: from joint control a smooth Cartesian start is no smooth joint one."""
    rates = {name: _spatial(name, value) for name, value in
             (("V0", V0), ("A0", A0), ("Vf", Vf), ("Af", Af))}
    if not under_cartesian_control:
        for name, value in rates.items():
            if np.any(value != 0.0):
                raise ValueError(
                    f"{name} = {value.tolist()} must be zero unless "
                    "under_cartesian_control=True (a node switching from joint to "
                    "Cartesian control must first stop)"
                )
    return rates


def _quaternion_ends(X0, Xf, rates):
    """Per end, (q, q_dot, q_ddot, v, a): the quaternion and its rates that the boundary
    angular rates imply (q_dot = 1/2 (0, w) * q), the goal's sign flipped so that the path
    goes the short way round, and the linear rates."""
    q0 = X0.rotation().ToQuaternion().wxyz()
    qf = Xf.rotation().ToQuaternion().wxyz()
    sign = 1.0 if q0 @ qf >= 0.0 else -1.0  # the short way round
    ends = []
    for q, V, A, s in ((q0, rates["V0"], rates["A0"], 1.0), (qf, rates["Vf"], rates["Af"], sign)):
        qd = 0.5 * _multiply(_pure(V[:3]), q)
        qdd = 0.5 * (_multiply(_pure(A[:3]), q) + _multiply(_pure(V[:3]), qd))
        ends.append((s * q, s * qd, s * qdd, V[3:], A[3:]))
    return ends


def _check_quaternion_clear_of_zero(components: JointTrajectory) -> None:
    """The unnormalised quaternion path stays at least MIN_QUATERNION_NORM from zero (on a
    grid): near zero its normalisation, and so the orientation, would jump."""
    times = np.linspace(0.0, components.duration, NORM_CHECK_SAMPLES)
    norms = [np.linalg.norm(components.sample(t)[0][3:]) for t in times]
    if min(norms) < MIN_QUATERNION_NORM:
        raise ValueError(
            f"the quaternion path comes within {min(norms):.3g} of zero (allowed range "
            f"[{MIN_QUATERNION_NORM}, 1]); reduce the boundary angular rates V0/A0/Vf/Af"
        )
