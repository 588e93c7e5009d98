"""ContactForceSensor: the total contact force between one body and a model instance.

.. pydrake_system::

    name: ContactForceSensor
    input_ports:
    - contact_results
    output_ports:
    - contact_force

From the plant's ContactResults, the sum over every point-pair contact between `body` and
any body of `other_instance` of the force ON `body` (N, world frame), and its norm:
`contact_force` = [fx, fy, fz, |f|]. Point pairs only: the bodies it is meant for (the
interact obstacle, R2's contact shapes) carry point-contact properties and no hydroelastic
ones, so the plant's hydroelastic-with-fallback model gives them point pairs; a hydroelastic
contact of `body` would raise rather than be dropped.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem


class ContactForceSensor(LeafSystem):
    def __init__(self, plant, body, other_instance):
        super().__init__()
        self._body = body.index()
        self._others = frozenset(plant.GetBodyIndices(other_instance))
        self._results_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._force_port = self.DeclareVectorOutputPort("contact_force", 4, self._calc)
        self._geometries = frozenset(plant.GetCollisionGeometriesForBody(body))

    def get_contact_results_input_port(self):
        return self._results_port

    def get_contact_force_output_port(self):
        return self._force_port

    def _calc(self, context, output):
        results = self._results_port.Eval(context)
        total = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            a, b = info.bodyA_index(), info.bodyB_index()
            if b == self._body and a in self._others:
                total += info.contact_force()  # on B
            elif a == self._body and b in self._others:
                total -= info.contact_force()
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            if {surface.id_M(), surface.id_N()} & self._geometries:
                raise ValueError("ContactForceSensor: a hydroelastic contact touches the "
                                 "sensed body; only point contact is summed")
        output.SetFromVector([*total, np.linalg.norm(total)])
