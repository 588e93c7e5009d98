"""The Multi-Loop embedded joint controller (paper II-A, II-C), one LeafSystem per loop.

Series-elastic joints (legs, waist, arm joint0..4), all at 5 kHz on the joint drivers::

    ImpedanceLoop --bundle--> TorqueLoop --bundle--> VelocityLoop --bundle--> CurrentLoop
      --bundle (voltage first)--> voltage selection (C++) --> (latch) --> plant

Rigid joints (neck and grippers at 5 kHz on their drivers; wrists and fingers at 500 Hz on
the brainstem)::

    PositionLoop --bundle--> VelocityLoop --bundle--> CurrentLoop --> ... --> plant

A bundle (`layout.py`) is one vector with the loop's whole result: its commands, its flags
and what its own update needs; the named outputs (torque_desired, voltage, ...) are fields
of it for users and logs. Every loop also reads the drivers' sensor vectors: `sensed`
(linear in the plant state: one C++ gain per chain, `r2_drake/plant/linear_sensors.py`),
the encoder's and the phase currents'.

Each system is vectorised over the joints it serves (N from the length of its per-joint
config list); gains per joint group come from `diagrams/multiloop_gains.yaml`
(`config.load_multiloop_gains`, schema `config.MultiLoopGains`), motor figures from the
controller's `config.ActuatorModel`. Motor-side quantities carry a `motor_` prefix (or are
currents/voltages); everything else is joint side. Motor angle = gear_ratio * joint-side
motor coordinate; spring_deflection = joint-side motor coordinate - link angle (so that
joint torque = spring_stiffness * spring_deflection; the model's `NAME/spring` joint
coordinate is its negative).

Firmware order in one tick (why the chain has one tick of latency, not four)
---------------------------------------------------------------------------
On the driver the four loops run one after another inside the same 5 kHz interrupt, so a
position sample reaches the bridge voltage within the tick. If each loop latched its output
in discrete state, Drake's simultaneous discrete updates would add a tick per loop. Instead:

1. Every loop's OUTPUT is a direct-feedthrough function of its inputs and of its own
   discrete state (integrators, filters, previous command). Evaluating the CurrentLoop's
   `voltage` at a tick pulls the VelocityLoop, TorqueLoop and ImpedanceLoop outputs through
   the diagram's dependency graph: impedance -> torque -> velocity -> current is one
   algebraic chain evaluated from that tick's sensor sample, in firmware order.
2. Every loop updates ITS OWN state in its own periodic update at its configured
   period. It is an UNRESTRICTED update (`BundleLoop._declare_update`), as is a discrete
   plant's step (MultibodyPlant with sampled output ports, MotorElectrics): Drake computes
   all of a tick's unrestricted updates from the same pre-update context, so each loop's
   update sees exactly the inputs its output used at that tick; each integrator is stepped
   once per its own period (no double counting, no system integrates another's state). A
   discrete update would run after the plant's step and see the stepped plant beside the
   other loops' old states: a mix no tick's law ever saw (on the legs it wound the current
   integral the wrong way, by the damping times the link acceleration).
3. The voltage is latched exactly ONCE, at the end of the chain: either the plant is
   discrete with the CurrentLoop's period (its step samples `voltage` at the tick and holds
   it), or a `VoltageLatch(current_loop.period)` (a zero-order hold sampling in the loops'
   phase) sits between `voltage` and a continuous or faster-stepping plant. Sample at t_k,
   voltage applied over [t_k, t_k+1): one tick.

Each loop computes its law ONCE per evaluation, in its bundle output (a compiled kernel,
`kernels/`), whose prerequisites are the loop's input ports, its discrete state and (outer
loops, for the breadcrumbs) the time; its named outputs and its update read the (cached)
bundle, so Drake's feedthrough and invalidation are exact. Each evaluation costs one Python
callback and one Eval per input port: at 5 kHz every crossing counts (about 2 us), so the
loops read whole vectors, never one signal per port.

Contract for the plant side: sensor outputs (encoder position, motor velocity, spring
deflection, link position/velocity, phase currents via `phase_currents.phase_currents_from_q`,
electrical angle = pole_pairs * motor angle) must be direct functions of the plant state at
the tick (quantisation and noise are fine); a sensor that latched its own sample in the
loops' (unrestricted) phase would add a tick of delay. The plant's outputs must not
feed through from `voltage` (no algebraic loop). `tests/unit/test_multiloop_chain.py` checks the
one-tick latency.
"""

from r2_drake.multiloop.config import ActuatorModel, MultiLoopGains, load_multiloop_gains
from r2_drake.multiloop.current_loop import CurrentLoop
from r2_drake.multiloop.impedance_loop import ImpedanceLoop
from r2_drake.multiloop.position_loop import PositionLoop
from r2_drake.multiloop.torque_loop import TorqueLoop
from r2_drake.multiloop.velocity_loop import VelocityLoop

__all__ = [
    "ActuatorModel",
    "CurrentLoop",
    "ImpedanceLoop",
    "MultiLoopGains",
    "PositionLoop",
    "TorqueLoop",
    "VelocityLoop",
    "load_multiloop_gains",
]
