"""Counts of the safety properties a robustness campaign checks, from the harness' series.

Each is a count, so that a campaign can assert 0 and a bad run shows how bad it was:

- feedback-limit excesses: the impedance feedback is clipped at its limit by design, so it
  can never be seen above it; what can be seen is the controller asking for more, i.e. the
  clipped feedback sitting at its limit. The count is the recorded (RoboDyn-rate) samples at
  which any series-elastic joint's |feedback| reached its limit (within 0.1 %, limit > 0).
  No phase of the climb saturates by design (with the start at rest, the 3-step climb's
  largest ratio is 0.13; without it the free right hip sagged against its 20 N m limit at
  t = 0.02 s, which this count reported), so every sample counts;
  an experiment that saturates on purpose must not use this count.
- hardstop crossings: the plant limits each series-elastic joint's motor side, but the link
  angle is motor + spring deflection, which can pass the joint's range (the source model's
  limits on the motor joint) when the spring is loaded at a hardstop. The count is the entries
  of a link angle into beyond-its-range, per joint, at the recorded samples. Rigid joints are
  left out: their limits are the plant's own constraints.
- non-finite values: every NaN or infinity in the recorded series.
"""

import numpy as np

from r2_drake.experiments.harness import ExperimentHarness

LIMIT_REACHED = 0.999  # |feedback| / limit at which the feedback counts as clipped


def feedback_limit_excesses(harness: ExperimentHarness) -> int:
    feedback, limit = harness.series("feedback_torque"), harness.series("torque_limit")
    lim = limit.values
    reached = (lim > 0) & (np.abs(feedback.values) >= LIMIT_REACHED * lim)
    return int(np.count_nonzero(reached.any(axis=1)))


def hardstop_crossings(harness: ExperimentHarness, state_series: str = "truth_plant_state") -> int:
    """Needs the plant state recorded as `state_series` (ExperimentHarness extra_series)."""
    plant, state = harness.station.plant, harness.series(state_series).values
    crossings = 0
    for name in harness.series("feedback_torque").names:
        motor = plant.GetJointByName(f"{name}/motor")
        spring = plant.GetJointByName(f"{name}/spring")
        link = state[:, motor.position_start()] + state[:, spring.position_start()]
        beyond = (link < motor.position_lower_limits()[0]) | (
            link > motor.position_upper_limits()[0])
        crossings += int(np.count_nonzero(np.diff(beyond.astype(int), prepend=0) == 1))
    return crossings


def nonfinite_values(harness: ExperimentHarness, keys) -> int:
    return int(sum(np.count_nonzero(~np.isfinite(harness.series(k).values)) for k in keys))
