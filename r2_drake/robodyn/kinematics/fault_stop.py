"""The TrajectoryMonitor's joint-fault stop, not a system.

The drives latch a fault code per joint (`r2_drake.layout.current`; the monitor's
`joint_fault` input, monitored order). A joint whose drive newly reports one is recorded in
the status (`joint_faults`) and an event. If its bridge is open (every code but those in
`DRIVING_FAULTS`, e.g. 3, the sensorless fallback, which still drives) while a goal runs,
the goal is interrupted and the faulted joints are released to their measured positions
(their commands follow the limp joint, which no longer holds any torque) while the others
stop smoothly: the same `release` request as a deviation (`DeviationRelease.release`), the
monitor halted as after one.

`FaultStop` holds no state of its own: the recorded joints are on `MonitorStatus`; the
monitor passes in its goal-stopping (`goal_queue`) and event bookkeeping.
"""

import dataclasses
import logging

import numpy as np

from r2_drake.layout import DRIVING_FAULTS, FAULT_NAMES
from r2_drake.robodyn.kinematics.records import MonitorStatus
from r2_drake.robodyn.kinematics.release import DeviationRelease


class FaultStop:
    """For `monitored` joint names and the monitor's `release`; `stop_goal(status, t,
    state, message)` ends the active goal and `event(status, t, text, level)` records an
    event (the monitor's own)."""

    def __init__(self, monitored: tuple[str, ...], release: DeviationRelease, stop_goal,
                 event):
        self._monitored = monitored
        self._release = release
        self._stop_goal = stop_goal
        self._event = event

    def check(self, status: MonitorStatus, t: float, codes, measured, command,
              running: bool) -> tuple[MonitorStatus, bool]:
        """Records newly faulted drives (`codes`, monitored order); stops a `running` goal
        for an open bridge, given the `measured` positions and the `command` (monitored
        order; None: position_measured unconnected, nothing to release to). Returns the
        status and whether the goal was stopped."""
        new = [i for i in np.flatnonzero(codes != 0.0)
               if self._monitored[i] not in status.joint_faults]
        if not new:
            return status, False
        text = ", ".join(f"{self._monitored[i]} {int(codes[i])} "
                         f"({FAULT_NAMES.get(int(codes[i]), 'unknown')})" for i in new)
        status = dataclasses.replace(status, joint_faults=(
            *status.joint_faults, *(self._monitored[i] for i in new)))
        status = self._event(status, t, f"joint fault: {text}", logging.ERROR)
        open_bridges = [i for i in new if int(codes[i]) not in DRIVING_FAULTS]
        if not (running and open_bridges and measured is not None):
            return status, False
        status = self._stop_goal(status, t, "interrupted", f"joint fault: {text}")
        released = np.array(open_bridges)
        lag = np.where(measured[released] >= command[released], 1.0, -1.0)
        status, joints = self._release.release(status, released, measured, lag, t)
        return self._event(status, t, f"fault stop: releasing {joints} to the measured "
                                      "position, stopping the others", logging.WARNING), True
