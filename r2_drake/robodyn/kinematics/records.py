"""What the TrajectoryMonitor records: goals, plans and events (its status, paper III-A).

Goal states: "pending" (queued or waiting in an interrupted plan), "active" (sent to the
manager), "done", "interrupted" (a deviation replan or a newer command stopped it),
"failed" (unreachable or refused by the planner; the robot kept its commands).
Plan states: "pending", "active", "done", "interrupted", "failed"; `interrupted_step` is the
step to resume from. Times are simulation times in s (nan: not yet).
"""

import dataclasses
import math

import numpy as np

from r2_drake.robodyn.kinematics.goals import Goal, ManagerRequest, Plan


@dataclasses.dataclass(frozen=True)
class GoalRecord:
    goal_id: int
    kind: str  # "joint" | "cartesian" | "breadcrumbs"
    goal: Goal
    state: str = "pending"
    submitted: float = math.nan  # s
    started: float = math.nan  # s, when the manager began it
    finished: float = math.nan  # s, done, interrupted or failed
    plan_id: int | None = None
    step: int | None = None  # index in the plan
    message: str = ""
    position_residual: float = math.nan  # m, IK residual of an unreachable Cartesian goal
    rotation_residual: float = math.nan  # rad


@dataclasses.dataclass(frozen=True)
class PlanRecord:
    plan_id: int
    plan: Plan
    goal_ids: tuple[int, ...]  # the latest goal record of each step
    state: str = "pending"
    interrupted_step: int | None = None  # where it stopped (resume from here)
    resumed: int = 0  # count of resumptions


@dataclasses.dataclass(frozen=True)
class MonitorCommand:
    """An entry of the monitor's `command` input: acted on once (new `command_id`)."""

    command_id: int
    content: object  # a goal, a Plan, or Resume
    interrupt: bool = True  # True: supersede the active goal; False: queue behind it


@dataclasses.dataclass(frozen=True)
class Resume:
    plan_id: int  # resume this interrupted/failed plan from its interrupted step


@dataclasses.dataclass(frozen=True)
class MonitorStatus:
    goals: tuple[GoalRecord, ...] = ()
    plans: tuple[PlanRecord, ...] = ()
    queue: tuple[int, ...] = ()  # goal ids waiting, in order
    active: int | None = None  # goal id sent to the manager
    request: ManagerRequest = ManagerRequest(0, "none")  # the last request sent
    release_request: int | None = None  # id of a running deviation release (its last request)
    release_started: float = math.nan  # s, the replan that started the running release
    release_updates: int = 0  # count, re-targets of the running release to the measurement
    release_direction: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(0))  # +-1 per released joint: out of the deviation
    halted: bool = False  # after a deviation or failure: hold until told how to go on
    events: tuple[str, ...] = ()  # "t = ... s: what happened", oldest first
    deviation_ratio: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(0))  # |e| k scale / torque_limit per monitored joint
    last_command_id: int = 0
    joint_faults: tuple[str, ...] = ()  # monitored joints whose drive reported a fault

    def goal(self, goal_id: int) -> GoalRecord:
        return self.goals[goal_id - 1]

    def plan(self, plan_id: int) -> PlanRecord:
        return self.plans[plan_id - 1]

    def with_goal(self, record: GoalRecord) -> "MonitorStatus":
        return dataclasses.replace(self, goals=_placed(self.goals, record.goal_id, record))

    def with_plan(self, record: PlanRecord) -> "MonitorStatus":
        return dataclasses.replace(self, plans=_placed(self.plans, record.plan_id, record))


def _placed(records: tuple, record_id: int, record) -> tuple:
    """`records` with `record` as entry `record_id` (1-based): replaced, or appended if new."""
    records = list(records)
    if record_id > len(records):
        records.append(record)
    else:
        records[record_id - 1] = record
    return tuple(records)
