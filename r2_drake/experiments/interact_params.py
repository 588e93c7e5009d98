"""The human-interaction experiment's parameters and targets (typed YAML: `--params`)."""

import dataclasses
import math

from r2_drake.errors import ConfigError
from r2_drake.experiments.tap_rule import TapRuleParams
from r2_drake.yaml_config import load_checked

# The forearm load cell of each arm (JR3): the tap rule reads the moving arm's.
LOAD_CELL = {"r2/left_arm": "r2/left_arm/forearm/jr3", "r2/right_arm": "r2/right_arm/forearm/jr3"}


@dataclasses.dataclass
class InteractParams:
    station: str = "interact.yaml"  # station config (diagrams/), with an `obstacle`
    arm: str = "r2/left_arm"  # the moving arm (its forearm load cell runs the tap rule)
    plan_start: float = 0.2  # s, when the plan is submitted
    # The plan: one joint goal per step, {joint: target (rad)}; unnamed joints hold.
    steps: list[dict[str, float]] = dataclasses.field(default_factory=lambda: [
        {"r2/left_arm/joint2": -2.0},
        {"r2/left_arm/joint2": -2.0, "r2/left_arm/joint3": -1.35},
    ])
    tap_delay: float = 0.2  # s, after the person's schedule ends, the tap starts
    tap_rule: TapRuleParams = dataclasses.field(default_factory=TapRuleParams)
    contact_threshold: float = 0.5  # N, contact force that counts as touching
    release_delay: float = 0.5  # s, after the replan: when the remaining force is read
    end_time: float = 6.5  # s, simulated time budget
    settle: float = 0.3  # s, run on after the plan is done
    # s, the contact force recorder's period: the plant step, since the first touch can peak
    # within one step (a 1 ms record once read 140 N of a 709 N one-step spike)
    contact_record_period: float = 0.0002
    # Targets (summary.json):
    detection_latency_target: float = 0.06  # s, first contact to replan: 3 RoboDyn cycles
    release_force_fraction_target: float = 0.2  # of the quasi-static peak, 0.5 s after
    # N: ISO/TS 15066's quasi-static limit for the hand (140 N; the forearm's is 160 N), held
    # by every plant-step sample including the first impact, and by the 50 ms mean
    peak_contact_force_target: float = 140.0
    quasi_static_force_target: float = 140.0
    max_feedback_torque_ratio_target: float = 1.0  # |feedback| / limit

    def check(self) -> None:
        if self.arm not in LOAD_CELL:
            raise ConfigError(f"arm = {self.arm!r}; allowed: {sorted(LOAD_CELL)}")
        if not self.steps or not all(self.steps):
            raise ConfigError(f"steps = {self.steps}; need at least one non-empty goal")
        for field in ("plan_start", "tap_delay", "settle"):
            if not (math.isfinite(getattr(self, field)) and getattr(self, field) >= 0):
                raise ConfigError(f"{field} = {getattr(self, field)}; must be finite and >= 0")
        for field in ("contact_threshold", "release_delay", "end_time", "contact_record_period",
                      "detection_latency_target", "release_force_fraction_target",
                      "peak_contact_force_target", "quasi_static_force_target",
                      "max_feedback_torque_ratio_target"):
            if not (math.isfinite(getattr(self, field)) and getattr(self, field) > 0):
                raise ConfigError(f"{field} = {getattr(self, field)}; must be finite and > 0")
        self.tap_rule.check()


def load_interact_params(filename) -> InteractParams:
    return load_checked(InteractParams, filename)
