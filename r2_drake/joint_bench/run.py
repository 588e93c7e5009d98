"""Running the joint bench: the applicable tests of one joint, the JSON, the plots, the table
title (the table itself is `r2_drake.io.summary.format_table` of `summary_metrics`).

`run_joint_bench(joint, config=...)` -> `BenchResult`; `write_outputs(result, out_dir)`
writes `joint_bench.json` and one PNG per test. Series-elastic joints run every test but
`position`; rigid joints (paper II-C) run current, velocity, limits, latency, position.
Metrics a joint's tests do not produce are null in the JSON.
"""

import dataclasses
import json
import time
from pathlib import Path

from r2_drake.errors import ConfigError
from r2_drake.io.summary import Metric
from r2_drake.joint_bench import measurements
from r2_drake.joint_bench.config import JointBenchConfig
from r2_drake.model.actuation import ActuationConfig
from r2_drake.multiloop import MultiLoopGains

TESTS = {
    "current": measurements.current_step,
    "velocity": measurements.velocity_tracking,
    "torque": measurements.torque_sweep,
    "stiffness": measurements.stiffness,
    "damping": measurements.damping_step,
    "limits": measurements.limits,
    "latency": measurements.latency,
    "position": measurements.position_step,
}
SERIES_ELASTIC_ONLY = ("torque", "stiffness", "damping")
RIGID_ONLY = ("position",)
METRICS = (
    "current_rise_time_s", "current_overshoot_pct", "current_sensorless_rms_error_pct",
    "velocity_rms_error_with_friction_ff", "velocity_rms_error_without_friction_ff",
    "velocity_rms_error_without_plant_friction", "friction_velocity_error_with_ff",
    "friction_velocity_error_without_ff", "friction_error_ratio",
    "friction_feedforward_error_ratio",
    "torque_bandwidth_hz", "stiffness_error_pct", "damping_ratio_error_pct",
    "max_feedback_torque_ratio", "hardstop_overshoot_rad", "sample_to_voltage_ticks",
)
# Metric -> the `BenchTargets` field it must stay at or below.
TARGETS = {"current_rise_time_s": "current_rise_time",
           "current_overshoot_pct": "current_overshoot_pct",
           "friction_error_ratio": "friction_error_ratio"}
SERIES_ELASTIC_TARGETS = ("friction_error_ratio",)  # judged on those groups only


@dataclasses.dataclass(frozen=True)
class BenchResult:
    joint: str
    group: str
    series_elastic: bool
    link_inertia: float  # kg m^2
    metrics: dict  # the JSON figures (every name of METRICS, None where not run)
    targets: dict  # the config's targets
    traces: dict  # test name -> measurements.Outcome.traces
    simulated_time: float  # s, summed over every run
    wall_time: float  # s

    @property
    def real_time_factor(self) -> float:
        return self.simulated_time / self.wall_time


def applicable_tests(series_elastic: bool) -> list[str]:
    excluded = RIGID_ONLY if series_elastic else SERIES_ELASTIC_ONLY
    return [name for name in TESTS if name not in excluded]


def run_joint_bench(joint: str, *, config: JointBenchConfig | None = None,
                    tests=None, actuation: ActuationConfig | None = None,
                    gains: MultiLoopGains | None = None) -> BenchResult:
    """Run `tests` (default: every applicable one) on `joint`'s stand.

    ValueError for an unknown joint, an unknown test, or a torque/stiffness/damping test
    on a joint without a series spring (and position on a series-elastic one).
    """
    bench = measurements.configured_bench(joint, config, actuation, gains)
    config, stand = bench.config, bench.stand
    tests = list(tests) if tests is not None else applicable_tests(stand.series_elastic)
    for name in tests:
        if name not in TESTS:
            raise ConfigError(f"test {name!r} unknown; allowed: {list(TESTS)}")
        if name in SERIES_ELASTIC_ONLY and not stand.series_elastic:
            raise ConfigError(f"joint {joint!r} has no series spring: test {name!r} needs a "
                              f"series-elastic joint (it can run {applicable_tests(False)})")
        if name in RIGID_ONLY and stand.series_elastic:
            raise ConfigError(f"joint {joint!r} is series-elastic: test {name!r} is for rigid "
                              f"joints (it can run {applicable_tests(True)})")
    metrics = dict.fromkeys(METRICS)
    traces = {}
    start = time.perf_counter()
    for name in tests:
        outcome = TESTS[name](bench)
        metrics.update(outcome.metrics)
        traces[name] = outcome.traces
    return BenchResult(
        joint=joint, group=stand.group_name, series_elastic=stand.series_elastic,
        link_inertia=stand.link_inertia, metrics=metrics,
        targets=dataclasses.asdict(config.targets), traces=traces,
        simulated_time=bench.simulated_time(), wall_time=time.perf_counter() - start)


def to_json(result: BenchResult) -> dict:
    return {"joint": result.joint, "group": result.group,
            "series_elastic": result.series_elastic, "link_inertia": result.link_inertia,
            **{k: _plain(v) for k, v in result.metrics.items()},
            "targets": result.targets, "simulated_time_s": result.simulated_time,
            "wall_time_s": result.wall_time, "real_time_factor": result.real_time_factor}


def summary_metrics(result: BenchResult) -> dict:
    """The metrics the run produced, those with a target as `Metric.at_most` (summary.json's
    verdict: the command exits 1 on a miss, like every experiment)."""
    targets = {name: field for name, field in TARGETS.items()
               if result.series_elastic or name not in SERIES_ELASTIC_TARGETS}
    return {name: Metric.at_most(value, result.targets[targets[name]])
            if name in targets else value
            for name, value in result.metrics.items() if value is not None}


def _plain(value):
    if value is None or isinstance(value, bool | int | str):
        return value
    return float(value)


def write_outputs(result: BenchResult, out_dir) -> list[Path]:
    """joint_bench.json and <test>.png under out_dir (created); returns the paths."""
    from r2_drake.joint_bench.plots import plot_test

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path = out / "joint_bench.json"
    json_path.write_text(json.dumps(to_json(result), indent=2) + "\n")
    paths = [json_path]
    for name, traces in result.traces.items():
        paths.append(plot_test(traces, out / f"{name}.png", title=f"{result.joint}: {name}"))
    return paths


def heading(result: BenchResult) -> str:
    """The title line of the metrics table: the joint and its stand."""
    return (f"joint bench: {result.joint} (group {result.group}, "
            f"{'series-elastic' if result.series_elastic else 'rigid'}, "
            f"link inertia {result.link_inertia:.4g} kg m^2)")
