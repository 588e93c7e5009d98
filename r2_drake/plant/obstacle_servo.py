"""ObstacleServo: the stiff position servo that moves an obstacle along its prismatic joint.

.. pydrake_system::

    name: ObstacleServo
    input_ports:
    - state
    - desired_state
    output_ports:
    - generalized_force

A PD law with gravity compensation on one prismatic joint of a MultibodyPlant (s its
translation, v its rate, a its unit axis in the world, m the moved mass, g gravity):

    f = k (s_d - s) + d (v_d - v) - m g . a,        d = 2 zeta sqrt(k m)

`desired_state` is [s_d (m), v_d (m/s)] (a TrajectorySource of the schedule with its
derivative); `state` the plant's full state; `generalized_force` has the plant's
num_velocities entries, f on the joint's velocity and zero elsewhere, for the plant's applied
generalized force input (evaluated every plant step, explicitly: the constructor requires
k T^2 / m <= 0.5 and d T / m <= 0.5 for the plant step T, a margin of 4 or more on the
explicit stability bounds 4 and 2). It is Drake's own joint PD law (`PdControllerGains`)
taken outside the plant, because every plant actuator here is one of R2's drives (the motor
electrics and Multi-Loop chains take all the plant's actuators as R2's).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class ObstacleServo(LeafSystem):
    def __init__(self, plant, joint, *, stiffness: float, damping_ratio: float):
        super().__init__()
        if not (np.isfinite(stiffness) and stiffness > 0):
            raise ValueError(f"stiffness = {stiffness}; must be finite and > 0 (N/m)")
        if not (np.isfinite(damping_ratio) and damping_ratio >= 0):
            raise ValueError(f"damping_ratio = {damping_ratio}; must be finite and >= 0")
        if joint.num_velocities() != 1 or joint.type_name() != "prismatic":
            raise ValueError(f"joint {joint.name()!r} is {joint.type_name()}; need prismatic")
        body = joint.child_body()
        mass = body.default_mass()
        self._k = float(stiffness)
        self._d = 2.0 * damping_ratio * np.sqrt(stiffness * mass)
        step = plant.time_step()
        if step > 0 and max(self._k * step**2, self._d * step) / mass > 0.5:
            raise ValueError(f"stiffness = {stiffness} N/m, damping_ratio = {damping_ratio} "
                             f"on {mass} kg is too stiff for the explicit servo at a {step} s "
                             "plant step (k T^2 / m and d T / m must be <= 0.5)")
        context = plant.CreateDefaultContext()
        axis_W = joint.frame_on_parent().CalcRotationMatrixInWorld(context) @ \
            joint.translation_axis()
        self._gravity_force = -mass * float(plant.gravity_field().gravity_vector() @ axis_W)
        nq, nv = plant.num_positions(), plant.num_velocities()
        self._q, self._v = joint.position_start(), nq + joint.velocity_start()
        self._v_out, self._nv = joint.velocity_start(), nv
        self._state_port = self.DeclareVectorInputPort("state", nq + nv)
        self._desired_port = self.DeclareVectorInputPort("desired_state", 2)
        self._force_port = self.DeclareVectorOutputPort("generalized_force", nv, self._calc)

    def get_state_input_port(self):
        return self._state_port

    def get_desired_state_input_port(self):
        return self._desired_port

    def get_generalized_force_output_port(self):
        return self._force_port

    def damping(self) -> float:
        """d (N s/m)."""
        return self._d

    def _calc(self, context, output):
        x = self._state_port.Eval(context)
        s_d, v_d = self._desired_port.Eval(context)
        force = np.zeros(self._nv)
        force[self._v_out] = (self._k * (s_d - x[self._q]) + self._d * (v_d - x[self._v])
                              + self._gravity_force)
        output.SetFromVector(force)
