"""TapForce: a person's tap on the robot, a short half-sine force pulse on one body.

.. pydrake_system::

    name: TapForce
    output_ports:
    - spatial_forces
    - force

From `start` (set through `apply`, between simulation steps) for `duration` T:

    f_W(t) = F_W sin(pi (t - start) / T),    impulse = 2 F_W T / pi

applied at `point` of `body` (an `ExternallyAppliedSpatialForce` list for the plant's
applied spatial force input; no torque about the point). `force` is f_W (N, world frame) for
logs. Before the first tap and between taps the force is zero.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


class TapForce(LeafSystem):
    def __init__(self, body, point, force, duration: float):
        super().__init__()
        point, force = np.asarray(point, dtype=float), np.asarray(force, dtype=float)
        if point.shape != (3,) or force.shape != (3,) or not np.all(np.isfinite([*point,
                                                                                 *force])):
            raise ValueError(f"TapForce point = {point.tolist()}, force = {force.tolist()}; "
                             "each must be 3 finite numbers (m, N)")
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"TapForce duration = {duration}; must be finite and > 0 (s)")
        self._body_index, self._point = body.index(), point
        self._peak, self._duration = force, float(duration)
        self._start = self.DeclareDiscreteState([np.nan])
        self._spatial_forces_port = self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_spatial_forces)
        self._force_port = self.DeclareVectorOutputPort(
            "force", 3, lambda c, o: o.SetFromVector(self._force(c)))

    def get_spatial_forces_output_port(self):
        return self._spatial_forces_port

    def get_force_output_port(self):
        return self._force_port

    def impulse(self) -> np.ndarray:
        """The impulse of one tap (N s, world frame)."""
        return 2.0 * self._peak * self._duration / np.pi

    def apply(self, context, start: float) -> None:
        """Tap from time `start` (s, not before the context's time)."""
        if not (np.isfinite(start) and start >= context.get_time()):
            raise ValueError(f"tap start = {start}; must be finite and >= the current time "
                             f"{context.get_time()} s")
        context.SetDiscreteState(self._start, [float(start)])

    def _force(self, context) -> np.ndarray:
        phase = (context.get_time() - context.get_discrete_state(self._start).GetAtIndex(0)) \
            / self._duration
        if not 0.0 <= phase <= 1.0:  # NaN (no tap yet) compares False
            return np.zeros(3)
        return self._peak * np.sin(np.pi * phase)

    def _calc_spatial_forces(self, context, output):
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body_index
        force.p_BoBq_B = self._point
        force.F_Bq_W = SpatialForce(np.zeros(3), self._force(context))
        output.set_value([force])
