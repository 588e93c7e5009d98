"""The TrajectoryMonitor's deviation detection and release (paper III-A), not a system.

For each monitored joint i (the monitor's `monitored_joints` order):

    |q_measured_i - q_command_i| * k_i * scale > torque_limit_i   =>   replan
    |contact_residual_i| > residual_ratio * torque_limit_i          =>   replan (if ratio > 0)

On a replan the offending joints are released: a `release` request gives them a rapid
trajectory from their command to the measured position (a smooth release of force on the
obstacle) while the manager stops the others. The offending joints are those over the
threshold and, pushing on the same obstacle, every monitored joint whose ratio is above
`release_ratio`. As the force falls the obstacle's own compliance moves the joints back, so
the measurement at detection ends up inside the obstacle: for `release_track_time` after the
replan the release follows the measurement out of the deviation (a `release_update` whenever
a released joint has moved more than `release_tolerance` further out than its release
target; never back in, so command and joint cannot chase each other), and the command comes
to rest where the joint actually is rather than pulling it back into the obstacle.

`DeviationRelease` holds the bookkeeping on `MonitorStatus` (release_request, _started,
_updates, _direction); the goal records are `goal_queue`'s, the events and logging the
monitor's.
"""

import dataclasses

import numpy as np

from r2_drake.robodyn.kinematics.goals import ManagerProgress, ManagerRequest
from r2_drake.robodyn.kinematics.records import MonitorStatus

_EPS = 1e-9  # s, tolerance on the end of the tracking window (periodic-event times)


@dataclasses.dataclass(frozen=True)
class Deviation:
    """One tick's deviation check, per monitored joint."""

    measured: np.ndarray  # rad, position_measured
    command: np.ndarray  # rad, position_command in the monitored order
    scaled: np.ndarray  # N m, |measured - command| * k * scale
    tau: np.ndarray  # N m, torque_limit
    residual: np.ndarray  # N m, contact_residual (zeros: not checked)
    residual_limit: np.ndarray  # N m, residual_ratio * torque_limit (inf: not checked)

    @property
    def ratio(self) -> np.ndarray:  # unitless, 1 = the threshold
        return self.scaled / self.tau

    @property
    def over(self) -> np.ndarray:  # indices over either threshold
        return np.flatnonzero((self.scaled > self.tau) | self.residual_over)

    @property
    def residual_over(self) -> np.ndarray:  # bool, the residual detector's joints
        return np.abs(self.residual) > self.residual_limit

    @property
    def out(self) -> np.ndarray:
        """+-1, the way the obstacle pushes each joint: the sign of the external torque (minus
        the residual) where the residual saw it (at the first tick the error is still small
        and may point either way), else the way the measurement lags behind the command."""
        lag = np.where(self.measured >= self.command, 1.0, -1.0)
        return np.where(self.residual_over, -np.sign(self.residual), lag)


class DeviationRelease:
    """The monitor's detection and release for `params` (a TrajectoryMonitorParams, checked
    by the monitor), `monitored` joint names and their `index` in the manager's order."""

    def __init__(self, params, monitored: tuple[str, ...], index: np.ndarray):
        self._params = params
        self._monitored = monitored
        self._index = index
        self._monitored_of = {int(j): i for i, j in enumerate(index)}  # manager -> ours

    def measure(self, measured, command, k, tau, residual=None) -> Deviation:
        """`residual`: the contact residual (N m) to check too, or None."""
        scaled = np.abs(measured - command) * k * self._params.scale
        if residual is None:
            return Deviation(measured, command, scaled, tau, np.zeros_like(scaled),
                             np.full_like(scaled, np.inf))
        return Deviation(measured, command, scaled, tau, np.asarray(residual, dtype=float),
                         self._params.residual_ratio * tau)

    def detail(self, deviation: Deviation) -> str:
        """The joints over a threshold and which detector saw each, for the interrupted
        goal's message."""
        d, parts = deviation, []
        for i in d.over:
            seen = []
            if d.scaled[i] > d.tau[i]:
                seen.append(f"|e| = {abs(d.measured[i] - d.command[i]):.4g} rad, |e| k scale = "
                            f"{d.scaled[i]:.4g} > {d.tau[i]:.4g} N m")
            if d.residual_over[i]:
                seen.append(f"torque residual |r| = {abs(d.residual[i]):.4g} > "
                            f"{d.residual_limit[i]:.4g} N m")
            parts.append(f"{self._monitored[i]} {', '.join(seen)}")
        return "; ".join(parts)

    def start(self, status: MonitorStatus, deviation: Deviation,
              t: float) -> tuple[MonitorStatus, str]:
        """The `release` request (joints over the threshold or over `release_ratio` of it)
        and its bookkeeping; halts the monitor. Returns the status and the event text."""
        d, ratio = deviation, self._params.release_ratio
        released = np.union1d(d.over, np.flatnonzero(d.scaled > ratio * d.tau))
        status, joints = self.release(status, released, d.measured, d.out[released], t)
        return status, (f"replan: releasing {joints} (deviation ratio > {ratio:g}) to the "
                        "measured position, stopping the others")

    def release(self, status: MonitorStatus, released, measured, direction,
                t: float) -> tuple[MonitorStatus, list[str]]:
        """The `release` request of the monitored joints `released` (indices) to their
        `measured` positions, the others stopping, each then followed out of the deviation
        along `direction` (+-1 per released joint); halts the monitor. Returns the status and
        the released joints' names."""
        request = ManagerRequest(
            status.request.request_id + 1, "release",
            release_indices=tuple(int(self._index[i]) for i in released),
            release_positions=tuple(float(measured[i]) for i in released))
        status = dataclasses.replace(status, request=request, release_request=request.request_id,
                                     release_started=t, release_updates=0,
                                     release_direction=direction, halted=True)
        return status, [self._monitored[i] for i in released]

    def done(self, status: MonitorStatus, progress: ManagerProgress, t: float) -> bool:
        """The running release's last request is done and its tracking window is over."""
        return (status.release_request == progress.request_id and progress.state == "done"
                and t >= status.release_started + self._params.release_track_time - _EPS)

    def tracking(self, status: MonitorStatus, t: float) -> bool:
        return t <= status.release_started + self._params.release_track_time + _EPS

    def track(self, status: MonitorStatus, measured) -> MonitorStatus:
        """During `release_track_time`: moves the release targets out of the deviation to
        the measured positions (all monitored joints) once one is more than
        `release_tolerance` further out (a `release_update` request)."""
        last = status.request
        mine = [self._monitored_of[j] for j in last.release_indices]
        out = status.release_direction
        moved = np.maximum((measured[mine] - last.release_positions) * out, 0.0)
        if np.max(moved) <= self._params.release_tolerance:
            return status
        target = np.asarray(last.release_positions) + out * moved
        request = dataclasses.replace(last, request_id=last.request_id + 1,
                                      kind="release_update",
                                      release_positions=tuple(float(x) for x in target))
        return dataclasses.replace(status, request=request, release_request=request.request_id,
                                   release_updates=status.release_updates + 1)
