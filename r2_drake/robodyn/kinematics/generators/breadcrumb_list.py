"""Joint breadcrumbs fed straight through, bypassing generation (paper, section III-A).

A user's list of breadcrumbs (t, q[, v[, a]]) becomes a `JointTrajectory` that passes
through every one of them exactly; between breadcrumbs it interpolates with the highest
order the data supports:

- q only: linear (v is the segment's slope, a = 0);
- q and v: cubic Hermite (C1; a is the cubic's second derivative, jumping at breadcrumbs);
- q, v and a: quintic Hermite (C2; q, v and a all met at every breadcrumb).

The first breadcrumb is at t = 0 (the start of the trajectory), times strictly increase,
and the duration is the last breadcrumb's time. Sampling follows `interface.JointTrajectory`
(a hold at the last position after the end). Breadcrumbs are the caller's: they are checked
for shape and finiteness, not against velocity or acceleration limits.
"""

import numpy as np

from r2_drake.robodyn.kinematics.generators.interface import JointTrajectory


class BreadcrumbTrajectory(JointTrajectory):
    """Interpolates breadcrumbs at `times` (s, shape (m,)); `q`, `v`, `a` of shape
    (m, num_joints); `v` and `a` optional (`a` needs `v`)."""

    def __init__(self, times, q, v=None, a=None):
        times = _array("times", times, 1)
        m = times.size
        if m < 2:
            raise ValueError(f"times has {m} entries; expected at least 2 breadcrumbs")
        if times[0] != 0.0:
            raise ValueError(
                f"times[0] = {float(times[0])!r} must be 0 (the trajectory's start)"
            )
        steps = np.diff(times)
        bad = np.flatnonzero(steps <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(
                f"times[{i}] = {float(times[i])!r} must be greater than times[{i - 1}] = "
                f"{float(times[i - 1])!r} (strictly increasing)"
            )
        q = _array("q", q, 2, m)
        n = q.shape[1]
        if v is None and a is not None:
            raise ValueError("a was given without v; give v too (or neither)")
        v = None if v is None else _array("v", v, 2, m, n)
        a = None if a is None else _array("a", a, 2, m, n)
        self._times = times
        self._coefficients = _coefficients(steps[:, None], q, v, a)
        self._last = m - 2
        first = self._evaluate_piece(0, 0.0)
        last = self._evaluate_piece(m - 2, steps[-1])
        start = (q[0], first[1] if v is None else v[0], first[2] if a is None else a[0])
        final = (q[-1], last[1] if v is None else v[-1], last[2] if a is None else a[-1])
        super().__init__(start, final, times[-1])

    def _evaluate(self, t):
        piece = min(int(np.searchsorted(self._times, t, side="right")) - 1, self._last)
        return self._evaluate_piece(piece, t - self._times[piece])

    def _evaluate_piece(self, piece, dt):
        c = self._coefficients[piece]  # (6, n): q(dt) = sum c[k] dt^k
        q = c[0] + dt * (c[1] + dt * (c[2] + dt * (c[3] + dt * (c[4] + dt * c[5]))))
        v = c[1] + dt * (2 * c[2] + dt * (3 * c[3] + dt * (4 * c[4] + dt * 5 * c[5])))
        a = 2 * c[2] + dt * (6 * c[3] + dt * (12 * c[4] + dt * 20 * c[5]))
        return q, v, a


def _coefficients(h, q, v, a):
    """Polynomial coefficients (m-1, 6, n) of each piece, in the time since its start."""
    c = np.zeros((h.shape[0], 6, q.shape[1]))
    dq = q[1:] - q[:-1]
    c[:, 0] = q[:-1]
    if v is None:
        c[:, 1] = dq / h
        return c
    v0, v1 = v[:-1], v[1:]
    c[:, 1] = v0
    if a is None:
        c[:, 2] = (3.0 * dq / h - 2.0 * v0 - v1) / h
        c[:, 3] = (-2.0 * dq / h + v0 + v1) / h**2
        return c
    a0, a1 = a[:-1], a[1:]
    c[:, 2] = 0.5 * a0
    c[:, 3] = (20.0 * dq - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h**2) / (2 * h**3)
    c[:, 4] = (-30.0 * dq + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (
        2 * h**4
    )
    c[:, 5] = (12.0 * dq - 6.0 * (v1 + v0) * h - (a0 - a1) * h**2) / (2 * h**5)
    return c


def _array(name, value, ndim, *shape):
    array = np.asarray(value, dtype=float)
    if array.ndim != ndim or array.shape[: len(shape)] != shape:
        expected = " x ".join(str(s) for s in shape) or "any"
        raise ValueError(
            f"{name} has shape {array.shape}; expected {ndim} dimension(s) starting {expected}"
        )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        index = tuple(int(i) for i in bad[0])
        raise ValueError(f"{name}{list(index)} = {float(array[index])!r} must be finite")
    return array


def from_breadcrumbs(breadcrumbs) -> BreadcrumbTrajectory:
    """A trajectory through a list of breadcrumbs (t, q), (t, q, v) or (t, q, v, a)
    (all of the same form), t in s from the start, q/v/a one entry per joint."""
    crumbs = list(breadcrumbs)
    if not crumbs:
        raise ValueError("breadcrumbs is empty; expected at least 2 (t, q[, v[, a]])")
    sizes = {len(crumb) for crumb in crumbs}
    if len(sizes) != 1 or not sizes <= {2, 3, 4}:
        raise ValueError(
            f"breadcrumbs have lengths {sorted(sizes)}; expected all (t, q), all (t, q, v) "
            "or all (t, q, v, a)"
        )
    columns = list(zip(*crumbs, strict=True))
    try:
        fields = [np.array(column, dtype=float) for column in columns]
    except ValueError as error:
        raise ValueError(
            f"breadcrumbs: q, v, a must all have one entry per joint ({error})"
        ) from None
    return BreadcrumbTrajectory(*fields)
