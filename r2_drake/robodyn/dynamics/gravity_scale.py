"""GravityScale: the per-limb gravity compensation factor, blended on and off.

.. pydrake_system::

    name: GravityScale
    input_ports:
    - desired_gravity_scale
    output_ports:
    - gravity_scale
    - limb_gravity_scale

Paper III-B and IV-A: gravity compensation is switched on for Earth tests and off on orbit,
and per limb in ARGOS, where the offload carries the base leg but not the reaching leg. The
factor s in [0, 1] of each limb moves toward its desired value by at most `rate * period` per
50 Hz step (`blend.rate_limit`), so switching compensation or moving it to the other leg at a
base change never makes the gravity torque jump. `gravity_scale` repeats each limb's factor
for each of its series-elastic joints (in the order given to the constructor), ready for
InverseDynamics' `gravity_scale` input: scaling the gravity vector or the gravity torque is the
same, gravity torques being linear in g. At initialisation the state takes the desired values.
"""

import dataclasses
from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.robodyn.dynamics.blend import declare_blended_state
from r2_drake.robodyn.validation import require_in_range, require_positive


def limb_of_joint(joint_name: str) -> str:
    """The limb a source joint belongs to: its name without the last part
    (`r2/left_leg/joint3` -> `r2/left_leg`, `r2/waist/joint0` -> `r2/waist`)."""
    return joint_name.rsplit("/", 1)[0]


@dataclasses.dataclass
class GravityScaleParams:
    period: float = 0.02  # s, RoboDyn's update period (50 Hz)
    rate: float = 0.5  # 1/s, fastest change of a limb's factor (0 -> 1 in 2 s)

    def check(self) -> None:
        """ConfigError naming the field."""
        require_positive("period", self.period)
        require_positive("rate", self.rate)


class GravityScale(LeafSystem):
    """Blended gravity factor per limb; `joint_limbs[i]` is the limb of output joint i."""

    def __init__(self, joint_limbs: Sequence[str], params: GravityScaleParams | None = None):
        super().__init__()
        params = params or GravityScaleParams()
        if len(joint_limbs) < 1:
            raise ValueError("joint_limbs is empty; give the limb of each series-elastic joint")
        params.check()
        self._limbs = tuple(dict.fromkeys(joint_limbs))
        self._joint_limb = np.array([self._limbs.index(limb) for limb in joint_limbs])
        self._max_step = params.rate * params.period
        num_limbs = len(self._limbs)
        self._desired_port = self.DeclareVectorInputPort("desired_gravity_scale", num_limbs)
        self._state = declare_blended_state(
            self, np.zeros(num_limbs), params.period, self._max_step, self._desired
        )
        self._gravity_scale_port = self.DeclareVectorOutputPort(
            "gravity_scale", len(joint_limbs), self._calc_gravity_scale,
            {self.discrete_state_ticket(self._state)},
        )
        self._limb_gravity_scale_port = self.DeclareStateOutputPort(
            "limb_gravity_scale", self._state
        )

    def limbs(self) -> tuple[str, ...]:
        """The limbs in `desired_gravity_scale` / `limb_gravity_scale` order."""
        return self._limbs

    def _desired(self, context) -> np.ndarray:
        return require_in_range(
            "desired_gravity_scale", self._desired_port.Eval(context), 0.0, 1.0
        )

    def _calc_gravity_scale(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[self._joint_limb])

    def get_desired_gravity_scale_input_port(self):
        return self._desired_port

    def get_gravity_scale_output_port(self):
        return self._gravity_scale_port

    def get_limb_gravity_scale_output_port(self):
        return self._limb_gravity_scale_port
