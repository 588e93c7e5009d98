"""TapRule: the application-layer rule of paper IV-C, "continue upon sensing a small impulse
in the six-axis load cell".

Fed one load-cell force sample f_k (N, the sensor frame) every supervisor period dt, the rule
keeps the last `window + baseline` seconds. With W the newest `window` seconds and B the
`baseline` seconds before them,

    f_B = mean of f over B,        J = sum over W of |f_k - f_B| dt        (N s)

and it fires when J > `threshold` and the newest sample is back within `return_tolerance`
of f_B: a pulse (a tap) that stands out from the slowly varying load (the hand's weight),
not a step (a contact that ends, a load that changes for good), whose J can be as large.
It is armed by the supervisor (after a deviation replan, once the release is done) and
fires once per arming; until the buffer holds a full baseline and window after arming it
stays quiet.

The load cell is what lets the robot move on next to a person, so a sample that is not
finite (a NaN or infinite reading: a failed cell or its link) is a sensor fault: the rule
disarms, records when (`sensor_fault_at`) and never fires again, so a failed cell cannot
resume motion (re-arming does not clear it). A stuck or dropped-out cell reads a constant,
whose impulse is 0: it never fires either (the robot waits), so it needs no detector here.
"""

import collections
import dataclasses
import math

import numpy as np

from r2_drake.errors import ConfigError


@dataclasses.dataclass
class TapRuleParams:
    window: float = 0.2  # s, the impulse integration window W
    baseline: float = 0.3  # s, the span B before W whose mean is the reference force
    threshold: float = 0.4  # N s, impulse above which the rule fires
    return_tolerance: float = 1.5  # N, |f_newest - f_B| below which the load is back

    def check(self) -> None:
        for field in ("window", "baseline", "threshold", "return_tolerance"):
            value = getattr(self, field)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"tap_rule.{field} = {value}; must be finite and > 0")


class TapRule:
    def __init__(self, params: TapRuleParams, period: float):
        params.check()
        if not (math.isfinite(period) and period > 0):
            raise ConfigError(f"period = {period}; must be finite and > 0 (s)")
        self.params, self._dt = params, float(period)
        self._n_window = max(1, round(params.window / period))
        self._n_baseline = max(1, round(params.baseline / period))
        self._samples: collections.deque = collections.deque(
            maxlen=self._n_window + self._n_baseline)
        self.armed = False
        self.fired_at = math.nan  # s, when it last fired
        self.last_impulse = 0.0  # N s, J at the last update
        self.peak_impulse = 0.0  # N s, largest J while armed
        self.sensor_fault_at = math.nan  # s, the first non-finite sample (then: never fires)

    def arm(self) -> None:
        self._samples.clear()
        self.armed = math.isnan(self.sensor_fault_at)
        self.peak_impulse = 0.0

    def update(self, t: float, force) -> bool:
        """Adds the sample at time t; True (once) when armed and the impulse exceeds the
        threshold."""
        sample = np.asarray(force, dtype=float)[:3].copy()
        if not np.isfinite(sample).all():
            if math.isnan(self.sensor_fault_at):
                self.sensor_fault_at = t
            self.armed, self.last_impulse = False, 0.0
            return False
        self._samples.append(sample)
        if not self.armed or len(self._samples) < self._samples.maxlen:
            self.last_impulse = 0.0
            return False
        samples = np.array(self._samples)
        reference = samples[:self._n_baseline].mean(axis=0)
        self.last_impulse = float(
            np.linalg.norm(samples[self._n_baseline:] - reference, axis=1).sum() * self._dt)
        self.peak_impulse = max(self.peak_impulse, self.last_impulse)
        back = np.linalg.norm(samples[-1] - reference) < self.params.return_tolerance
        if self.last_impulse > self.params.threshold and back:
            self.armed = False
            self.fired_at = t
            return True
        return False
