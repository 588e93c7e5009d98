"""TorqueLimits: the impedance loop's feedback torque limits, blended between configurations.

.. pydrake_system::

    name: TorqueLimits
    input_ports:
    - desired_torque_limit
    output_ports:
    - torque_limit

Paper III-B: the user or a supervisor sets per-joint limits (e.g. a strong base leg at
100 N m, a weak reaching leg at 20 N m, paper IV-A); the output moves toward them by at most
`rate * period` per 50 Hz step (`blend.rate_limit`), so a weak-to-strong change never makes
the feedback torque jump. The limit bounds only the impedance loop's feedback torque, never
the feedforward or gravity terms: that is how the full compensation effort is applied while
the forces a person can meet stay low (the ImpedanceLoop applies it). At initialisation the
output takes the desired limits (nothing to blend from).
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.robodyn.dynamics.blend import declare_blended_state
from r2_drake.robodyn.validation import require_finite, require_positive


@dataclasses.dataclass
class TorqueLimitsParams:
    period: float = 0.02  # s, RoboDyn's update period (50 Hz)
    rate: float = 100.0  # N m/s, fastest change of any joint's limit

    def check(self) -> None:
        """ConfigError naming the field."""
        require_positive("period", self.period)
        require_positive("rate", self.rate)


class TorqueLimits(LeafSystem):
    """Blended feedback torque limits for all `num_joints` series-elastic joints."""

    def __init__(self, num_joints: int, params: TorqueLimitsParams | None = None):
        super().__init__()
        params = params or TorqueLimitsParams()
        if num_joints < 1:
            raise ValueError(f"num_joints = {num_joints}; must be >= 1")
        params.check()
        self._max_step = params.rate * params.period
        self._desired_port = self.DeclareVectorInputPort("desired_torque_limit", num_joints)
        self._state = declare_blended_state(
            self, np.zeros(num_joints), params.period, self._max_step, self._desired
        )
        self._torque_limit_port = self.DeclareStateOutputPort("torque_limit", self._state)

    def _desired(self, context) -> np.ndarray:
        desired = require_finite("desired_torque_limit", self._desired_port.Eval(context))
        if np.any(desired < 0):
            raise ValueError(f"desired_torque_limit = {desired.tolist()}; must be >= 0 (N m)")
        return desired

    def get_desired_torque_limit_input_port(self):
        return self._desired_port

    def get_torque_limit_output_port(self):
        return self._torque_limit_port
