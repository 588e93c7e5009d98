"""LoadCell: six-axis force/torque sensors at welded sensor frames (ATI feet, JR3 arms).

.. pydrake_system::

    name: LoadCell
    input_ports:
    - reaction_forces
    output_ports:
    - wrench

R2's load cells sit between two rigid links (`r2/left_leg/ati` between ankle roll and foot,
`r2/left_arm/forearm/jr3` in the forearm, ...), which the description joins by weld joints.
What such a cell measures is the weld's reaction: Drake's joint reaction force F_CJc_Jc on the
child link at the child frame (the sensor frame), expressed there. `wrench` stacks, per cell,
[torque (N m, 3), force (N, 3)] in that frame, in the order of `weld_joints`.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import LeafSystem

# The load cell of each limb: the weld joint whose child frame is the sensor.
LOAD_CELLS = {
    "r2/left_leg/ati": "r2/fixed/left_ankle_roll/left_leg_ati",
    "r2/right_leg/ati": "r2/fixed/right_ankle_roll/right_leg_ati",
    "r2/left_arm/forearm/jr3": "r2/fixed/left_lower_arm/left_forearm_jr3",
    "r2/right_arm/forearm/jr3": "r2/fixed/right_lower_arm/right_forearm_jr3",
}


class LoadCell(LeafSystem):
    def __init__(self, plant, sensors: list[str], r2_instance):
        super().__init__()
        unknown = [s for s in sensors if s not in LOAD_CELLS]
        if unknown or not sensors:
            raise ValueError(f"load cells {sensors}; allowed: {sorted(LOAD_CELLS)}")
        self._joints = [int(plant.GetJointByName(LOAD_CELLS[s], r2_instance).index())
                        for s in sensors]
        self._sensors = tuple(sensors)
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * plant.num_joints()))
        self._wrench_port = self.DeclareVectorOutputPort("wrench", 6 * len(sensors),
                                                         self._calc_wrench)

    def sensors(self) -> tuple[str, ...]:
        return self._sensors

    def get_reaction_forces_input_port(self):
        return self._reaction_port

    def get_wrench_output_port(self):
        return self._wrench_port

    def _calc_wrench(self, context, output):
        forces = self._reaction_port.Eval(context)
        output.SetFromVector(np.concatenate([forces[j].get_coeffs() for j in self._joints]))
