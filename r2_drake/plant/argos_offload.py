"""ARGOS gravity offload: a constant upward force on R2's ARGOS support link.

.. pydrake_system::

    name: ArgosOffload
    output_ports:
    - spatial_forces

NASA-JSC's Active Response Gravity Offload System carries the robot from one attachment point
(`r2/objects/argos_support/argos_support_link`, on the pelvis) and actively follows it, so it
applies a vertical force equal to the robot's weight and nothing horizontal:

    f_W = -fraction * m_total * g_W   at the origin of the support link

The centre of mass is offloaded while each limb still feels its own weight about the
attachment, which is why the paper compensates gravity on the reaching leg only.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

SUPPORT_LINK = "r2/objects/argos_support/argos_support_link"


class ArgosOffload(LeafSystem):
    def __init__(self, plant, r2_instance, *, fraction: float = 1.0):
        super().__init__()
        if not 0.0 <= fraction <= 1.5 or not np.isfinite(fraction):
            raise ValueError(f"ArgosOffload fraction = {fraction}; allowed range [0, 1.5]")
        context = plant.CreateDefaultContext()
        mass = sum(
            plant.get_body(i).get_mass(context) for i in plant.GetBodyIndices(r2_instance)
        )
        force = ExternallyAppliedSpatialForce()
        force.body_index = plant.GetBodyByName(SUPPORT_LINK, r2_instance).index()
        force.p_BoBq_B = np.zeros(3)
        weight = -fraction * mass * plant.gravity_field().gravity_vector()
        force.F_Bq_W = SpatialForce(np.zeros(3), weight)
        self.offload_force_n = float(np.linalg.norm(force.F_Bq_W.translational()))
        self._forces = [force]
        self._spatial_forces_port = self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_forces,
        )

    def get_spatial_forces_output_port(self):
        return self._spatial_forces_port

    def _calc_forces(self, context, output):
        output.set_value(self._forces)
