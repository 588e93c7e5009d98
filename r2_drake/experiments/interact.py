"""Human interaction (paper IV-C): an arm follows a plan, a person's forearm moves into its
path and stays; the Trajectory Monitor sees the contact (the paper's |e| k scale > tau_lim,
or, a cycle after first touch, RoboDyn's torque residual: the series-elastic torque sensors
against the model's expected torque) and replans, releasing the force on the person
smoothly; after the person has left they tap the hand, and an application-layer rule
(`TapRule` on the forearm's six-axis load cell) resumes the plan from the interrupted step,
which then completes.

The script (`InteractScript`) talks to RoboDyn only through the station's `Supervisor`
(submit, status, resume, the tap); the replan is the monitor's own. The person (schedule,
servo, tap) is the station's `obstacle` config (diagrams/interact.yaml). Metrics and plots:
`interact_analysis`. Assumed values: models/README.md, "Interact experiment".
"""

import math
from pathlib import Path

from r2_drake.errors import ConfigError
from r2_drake.experiments.experiment import Analysis, Result, Script, run_experiment
from r2_drake.experiments.harness import ExperimentHarness
from r2_drake.experiments.interact_analysis import metrics, replan_time, write_plots
from r2_drake.experiments.interact_params import LOAD_CELL, InteractParams
from r2_drake.experiments.tap_rule import TapRule
from r2_drake.robodyn.kinematics.goals import JointGoal
from r2_drake.station import StationConfig


class InteractScript(Script):
    """Submits the plan; after the monitor's replan and release, arms the tap rule; taps once
    the person has left; resumes the plan when the rule fires; ends `settle` after
    completion. `observe` runs the tap rule on the forearm load cell every period."""

    def __init__(self, harness: ExperimentHarness, params: InteractParams):
        super().__init__(harness)
        config = harness.station.config
        self.params, self._log = params, harness.log
        columns = harness.station.columns("load_cell_wrench")
        self._cell_force = [columns.index(f"{LOAD_CELL[params.arm]}/{axis}")
                            for axis in ("fx", "fy", "fz")]
        self._tap_at = config.obstacle.present_until() + params.tap_delay
        self.rule = TapRule(params.tap_rule, config.robodyn_period)
        self._fired = False
        self.plan_id = None
        self.tap_time = self.resume_time = self.done_time = math.nan

    def observe(self, t: float) -> None:
        self._fired = self.rule.update(t, self.robot.read("load_cell_wrench")[self._cell_force])
        self._log.log_fields("/tap_rule", t, ["impulse", "armed", "sensor_fault"],
                             value=[self.rule.last_impulse, float(self.rule.armed),
                                    float(not math.isnan(self.rule.sensor_fault_at))])

    def run(self):
        params, robot = self.params, self.robot
        yield lambda t: t >= params.plan_start - 1e-9
        self.plan_id = robot.submit_plan([JointGoal(dict(step)) for step in params.steps],
                                         "interact")
        while True:
            yield self.period
            t, status = robot.time, robot.status()
            plan = status.plan(self.plan_id)
            if plan.state == "done":
                break
            interrupted = plan.state == "interrupted" and status.halted
            if interrupted and status.release_request is None and not self.rule.armed \
                    and not self._fired:
                self.rule.arm()
            if interrupted and math.isnan(self.tap_time) and t >= self._tap_at:
                self.world.tap(t)
                self.tap_time = t
            if self._fired and interrupted:
                robot.resume(self.plan_id)
                self.resume_time = t
        self.done_time = robot.time
        yield lambda t: t >= self.done_time + params.settle


def run(*, config: StationConfig, out: Path, params: InteractParams | None = None,
        record_html: bool = True) -> Result:
    params = params or InteractParams()
    params.check()
    if config.obstacle is None:
        raise ConfigError("interact: the station config has no `obstacle` (the person)")
    return run_experiment(
        "interact", config, out, script=lambda harness: InteractScript(harness, params),
        analyse=_analyse, end_time=params.end_time, record_html=record_html,
        extra_series=[("truth_obstacle_contact_force", params.contact_record_period)])


def _analyse(harness, script: InteractScript) -> Analysis:
    status = script.robot.status()
    info = {"events": list(status.events), "tap_time_s": script.tap_time,
            "resume_time_s": script.resume_time,
            "tap_rule_peak_impulse_ns": script.rule.peak_impulse}
    return Analysis(metrics(harness, script.params, status, script),
                    write_plots(harness, script.params, harness.out, replan_time(status)), info)
