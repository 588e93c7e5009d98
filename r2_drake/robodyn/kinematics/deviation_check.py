"""The TrajectoryMonitor's deviation and residual checks (paper III-A), not a system.

Every tick of a running goal the monitor compares each monitored joint's tracking error,
scaled by its stiffness, with its torque limit and, when `residual_ratio` > 0, the contact
residual with a fraction of that limit (formulas: `release`). The gains come from the
inputs when they are connected and from the params otherwise, so a bare monitor in a test
checks the same way as one in the full diagram. The residual is watched only on the
`residual_limbs`, so one station YAML serves robot variants that lack some of them. A joint
over either threshold interrupts the goal and starts the release.

`DeviationCheck` holds no state of its own: the deviation ratio and the release are on
`MonitorStatus`; the monitor passes in the port values and its goal-stopping and event
bookkeeping.
"""

import dataclasses
import logging

import numpy as np

from r2_drake.robodyn.kinematics.records import MonitorStatus
from r2_drake.robodyn.kinematics.release import DeviationRelease
from r2_drake.robodyn.validation import per_joint, require_positive


class DeviationCheck:
    """For `params` (a TrajectoryMonitorParams), `monitored` joint names and the monitor's
    `release`; `stop_goal(status, t, state, message)` ends the active goal and `event(status,
    t, text, level)` records an event (the monitor's own). ValueError for a bad `stiffness`
    or `torque_limit` default."""

    def __init__(self, params, monitored: tuple[str, ...], release: DeviationRelease,
                 stop_goal, event):
        self._release = release
        self._stop_goal = stop_goal
        self._event = event
        self._residual_watched = _watched(monitored, params.residual_limbs)
        self.watches_residual = params.residual_ratio > 0  # else contact_residual is unread
        m = len(monitored)
        self._k_default = require_positive("stiffness", per_joint("stiffness",
                                                                 params.stiffness, m))
        self._tau_default = require_positive("torque_limit", per_joint(
            "torque_limit", params.torque_limit, m))

    def check(self, status: MonitorStatus, t: float, measured, command, residual, stiffness,
              torque_limit) -> MonitorStatus:
        """Records the deviation ratio and replans on a deviation, given the `measured`
        positions, the `command` (monitored order), the contact `residual` (None:
        unconnected or not watched) and the `stiffness` and `torque_limit` inputs (None:
        unconnected, the params' values)."""
        k = self._k_default if stiffness is None else stiffness
        tau = self._tau_default if torque_limit is None else torque_limit
        if residual is not None:
            residual = residual * self._residual_watched
        deviation = self._release.measure(measured, command, k, tau, residual)
        status = dataclasses.replace(status, deviation_ratio=deviation.ratio)
        if not deviation.over.size:
            return status
        status = self._stop_goal(status, t, "interrupted",
                                 f"deviation: {self._release.detail(deviation)}")
        status, text = self._release.start(status, deviation, t)
        return self._event(status, t, text, logging.WARNING)


def _watched(monitored, limbs) -> np.ndarray:
    """1.0 for the monitored joints of `limbs` (all when empty), else 0.0. A limb the robot
    variant lacks watches nothing: one station YAML serves several variants."""
    if not limbs:
        return np.ones(len(monitored))
    return np.array([float(any(n.startswith(limb + "/") for limb in limbs))
                     for n in monitored])
