"""A one-motor joint for closing the Multi-Loop loops in tests (not the R2 joint bench).

Discrete at the controller period (an unrestricted update, as the loops'), it holds the
bridge voltage over each period (the single latch at the end of the Multi-Loop chain) and
integrates with `substeps` semi-implicit Euler steps. State x = [i_q, motor angle, motor
velocity, link angle, link velocity]; outputs are functions of the state only (no
feedthrough from `voltage`): the separate signals below, and packed in the Multi-Loop's
layouts (`r2_drake/layout.py`) what the loops read: `sensed` (`layout.sensed`,
series-elastic or not as the params), `encoder` (`layout.encoder`; counts are not modelled
and stay 0) and `phase_currents` (`layout.phase_currents`).
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake import layout
from r2_drake.multiloop.phase_currents import phase_currents_from_q


@dataclasses.dataclass(frozen=True)
class JointTestPlantParams:
    period: float = 0.0002  # s
    substeps: int = 20
    resistance: float = 0.8  # ohm
    inductance: float = 5e-4  # H
    back_emf_constant: float = 0.05  # V s/rad
    torque_constant: float = 0.05  # N m/A
    rotor_inertia: float = 1.5e-5  # kg m^2
    gear_ratio: float = 120.0
    coulomb_friction: float = 0.005  # N m, motor side
    viscous_friction: float = 5e-5  # N m s/rad, motor side
    friction_smoothing: float = 0.1  # rad/s, motor side
    pole_pairs: int = 4
    series_elastic: bool = True
    spring_stiffness: float = 1500.0  # N m/rad
    spring_damping: float = 0.5  # N m s/rad
    link_inertia: float = 0.05  # kg m^2
    load_torque: float = 0.0  # N m on the link (a constant "gravity")


class JointTestPlant(LeafSystem):
    def __init__(self, params: JointTestPlantParams):
        super().__init__()
        self._p = params
        self._voltage_port = self.DeclareVectorInputPort("voltage", 1)
        self._state_index = self.DeclareDiscreteState(5)
        # Unrestricted, like the loops' updates and a discrete MultibodyPlant's step: all
        # of a tick's run from the same sample.
        self.DeclarePeriodicUnrestrictedUpdateEvent(params.period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        n = params.gear_ratio
        outputs = {
            "current": lambda x: x[0],
            "phase_current_a": lambda x: phase_currents_from_q(x[0], self._theta_e(x))[0],
            "phase_current_b": lambda x: phase_currents_from_q(x[0], self._theta_e(x))[1],
            "electrical_angle": self._theta_e,
            "motor_position": lambda x: x[1],
            "motor_velocity": lambda x: x[2],
            "spring_deflection": lambda x: x[1] / n - x[3],
            "position_measured": lambda x: x[3],
            "velocity_measured": lambda x: x[4],
        }
        for name, function in outputs.items():
            self.DeclareVectorOutputPort(
                name, 1, lambda c, out, f=function: out.SetAtIndex(
                    0, f(c.get_discrete_state(self._state_index).value())), ticket)
        sensed = {"motor_velocity": "motor_velocity", "position": "position_measured",
                  "velocity": "velocity_measured"}
        if params.series_elastic:
            sensed["spring_deflection"] = "spring_deflection"
        bundles = {  # name: (layout, {field: the output above})
            "sensed": (layout.sensed(1, params.series_elastic), sensed),
            "encoder": (layout.encoder(1), {"motor_position": "motor_position",
                                            "electrical_angle": "electrical_angle"}),
            "phase_currents": (layout.phase_currents(1), {"phase_current_a": "phase_current_a",
                                                          "phase_current_b": "phase_current_b"}),
        }
        for name, (fields, signals) in bundles.items():
            functions = {field: outputs[signal] for field, signal in signals.items()}
            self.DeclareVectorOutputPort(
                name, fields.size, lambda c, out, fields=fields, functions=functions:
                out.SetFromVector(fields.pack(**{
                    field: f(c.get_discrete_state(self._state_index).value())
                    for field, f in functions.items()})), ticket)

    def _theta_e(self, x):
        return self._p.pole_pairs * x[1]

    def _update(self, context, state):
        p = self._p
        i, theta, omega, q, v = context.get_discrete_state(self._state_index).value()
        voltage = self._voltage_port.Eval(context)[0]
        h = p.period / p.substeps
        for _ in range(p.substeps):
            i += h * (voltage - p.resistance * i - p.back_emf_constant * omega) / p.inductance
            friction = (p.coulomb_friction * np.tanh(omega / p.friction_smoothing)
                        + p.viscous_friction * omega)
            if p.series_elastic:
                spring = (p.spring_stiffness * (q - theta / p.gear_ratio)
                          + p.spring_damping * (v - omega / p.gear_ratio))
                omega += h * (p.torque_constant * i - friction
                              + spring / p.gear_ratio) / p.rotor_inertia
                v += h * (p.load_torque - spring) / p.link_inertia
                theta += h * omega
                q += h * v
            else:
                inertia = p.rotor_inertia + p.link_inertia / p.gear_ratio**2
                omega += h * (p.torque_constant * i - friction
                              + p.load_torque / p.gear_ratio) / inertia
                theta += h * omega
                q, v = theta / p.gear_ratio, omega / p.gear_ratio
        state.get_mutable_discrete_state(self._state_index).SetFromVector([i, theta, omega, q, v])
