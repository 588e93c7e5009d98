"""The TrajectoryMonitor's goal queue (paper III-A), not a system.

Goals and plans are recorded on `MonitorStatus` and sent to the manager one at a time, so a
new command must decide what happens to the running goal and to those still queued: with
`interrupt` it supersedes both, otherwise it waits its turn. A plan cut short (its goal
stopped, or its queued steps dropped) remembers the step, so `resume` can re-run it from
there. These transitions are shared by the Python API, the `command` input, the deviation
check and the fault stop; keeping them here keeps the records consistent whichever of them
acts.

`GoalQueue` holds no state of its own: every call takes a status and returns the new one.
"""

import dataclasses
import logging
import math

from r2_drake.robodyn.kinematics.goals import (
    BreadcrumbGoal,
    CartesianGoal,
    CommandSpec,
    JointGoal,
    ManagerRequest,
    Plan,
    validate,
)
from r2_drake.robodyn.kinematics.records import GoalRecord, MonitorStatus, PlanRecord

_KINDS = {JointGoal: "joint", CartesianGoal: "cartesian", BreadcrumbGoal: "breadcrumbs"}


class GoalQueue:
    """For a manager's `spec` (commands are validated against it); `event(status, t, text,
    level)` records an event (the monitor's own)."""

    def __init__(self, spec: CommandSpec, event):
        self._spec = spec
        self._event = event

    def event(self, status: MonitorStatus, t: float, text: str,
              level=logging.INFO) -> MonitorStatus:
        """`status` with the event recorded by this queue's `event`."""
        return self._event(status, t, text, level)

    def submit(self, status: MonitorStatus, command, t: float,
               interrupt: bool) -> tuple[MonitorStatus, int]:
        """Records a goal or a Plan and queues it; returns the status and the goal or plan
        id. ValueError (nothing changes) if the command is bad."""
        validate(command, self._spec)
        if isinstance(command, Plan):
            plan_id = len(status.plans) + 1
            first = len(status.goals) + 1
            for k, step in enumerate(command.steps):
                status = status.with_goal(GoalRecord(first + k, _KINDS[type(step)], step,
                                                     submitted=t, plan_id=plan_id, step=k))
            ids = tuple(range(first, first + len(command.steps)))
            status = status.with_plan(PlanRecord(plan_id, command, ids))
            status = self._event(status, t, f"plan {plan_id} {command.name!r} submitted, "
                                            f"{len(ids)} steps (goals {ids[0]}-{ids[-1]})")
            return self._enqueue(status, ids, t, interrupt), plan_id
        goal_id = len(status.goals) + 1
        status = status.with_goal(GoalRecord(goal_id, _KINDS[type(command)], command,
                                             submitted=t))
        status = self._event(status, t, f"goal {goal_id} ({_KINDS[type(command)]}) submitted")
        return self._enqueue(status, (goal_id,), t, interrupt), goal_id

    def resume(self, status: MonitorStatus, plan_id, t: float,
               interrupt: bool) -> tuple[MonitorStatus, int]:
        """Queues an interrupted or failed plan again from its interrupted step; returns the
        status and the new goal id of that step. ValueError (nothing changes) otherwise."""
        if not isinstance(plan_id, int) or not 1 <= plan_id <= len(status.plans):
            raise ValueError(f"plan_id = {plan_id!r}; allowed: 1..{len(status.plans)}")
        plan = status.plan(plan_id)
        if plan.state not in ("interrupted", "failed"):
            raise ValueError(f"plan {plan_id} is {plan.state!r}; only an interrupted or failed "
                             "plan can be resumed")
        k = plan.interrupted_step
        goal_id = len(status.goals) + 1
        step = plan.plan.steps[k]
        status = status.with_goal(GoalRecord(goal_id, _KINDS[type(step)], step, submitted=t,
                                             plan_id=plan_id, step=k))
        ids = (*plan.goal_ids[:k], goal_id, *plan.goal_ids[k + 1:])
        status = status.with_plan(dataclasses.replace(plan, goal_ids=ids, state="active",
                                                      resumed=plan.resumed + 1))
        status = self._event(status, t, f"plan {plan_id} resumed at step {k} (goal {goal_id})")
        return self._enqueue(status, ids[k:], t, interrupt), goal_id

    def stop_goal(self, status: MonitorStatus, t: float, state: str, message: str,
                  residuals=(math.nan, math.nan)) -> MonitorStatus:
        """Ends the active goal as interrupted/failed; its plan remembers the step."""
        record = dataclasses.replace(status.goal(status.active), state=state, finished=t,
                                     message=message, position_residual=residuals[0],
                                     rotation_residual=residuals[1])
        status = status.with_goal(record)
        if record.plan_id is not None:
            plan = status.plan(record.plan_id)
            status = status.with_plan(dataclasses.replace(
                plan, state="failed" if state == "failed" else "interrupted",
                interrupted_step=record.step))
        status = self._event(status, t, f"goal {record.goal_id} {state}: {message}",
                             logging.WARNING)
        return self._drop_queue(dataclasses.replace(status, active=None))

    def dispatch(self, status: MonitorStatus, t: float) -> MonitorStatus:
        """Sends the next queued goal as the request, unless one runs or the monitor holds."""
        if status.active is not None or status.halted or not status.queue:
            return status
        goal_id, queue = status.queue[0], status.queue[1:]
        record = status.goal(goal_id)
        status = status.with_goal(dataclasses.replace(record, state="active"))
        if record.plan_id is not None:
            plan = status.plan(record.plan_id)
            status = status.with_plan(dataclasses.replace(plan, state="active"))
        request = ManagerRequest(status.request.request_id + 1, "goal", record.goal)
        return dataclasses.replace(status, queue=queue, active=goal_id, request=request,
                                   release_request=None)

    def _enqueue(self, status, ids, t, interrupt):
        if interrupt:
            if status.active is not None:
                status = self.stop_goal(status, t, "interrupted",
                                        f"superseded by goal {ids[0]}")
            status = self._drop_queue(status)
        status = dataclasses.replace(status, queue=(*status.queue, *ids), halted=False)
        return self.dispatch(status, t)

    def _drop_queue(self, status):
        """Queued goals stay pending; a plan that had goals queued is interrupted there."""
        for goal_id in status.queue:
            record = status.goal(goal_id)
            if record.plan_id is not None:
                plan = status.plan(record.plan_id)
                if plan.state in ("active", "pending"):
                    status = status.with_plan(dataclasses.replace(
                        plan, state="interrupted", interrupted_step=record.step))
        return dataclasses.replace(status, queue=())
