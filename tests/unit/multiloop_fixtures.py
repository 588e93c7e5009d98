"""What the Multi-Loop loop tests share: a two-joint actuator model and the ways to drive
one loop by hand (fixed inputs, one update at a time)."""

import numpy as np

from r2_drake import layout
from r2_drake.multiloop import ActuatorModel

T = 0.0002
N = 2  # joints of `actuators()`
SENSED = layout.sensed(N, series_elastic=True)
ENCODER = layout.encoder(N)


def actuators(**overrides):
    values = dict(
        gear_ratio=[100.0, 160.0], rotor_inertia=[1e-5, 6e-5], torque_constant=[0.05, 0.1],
        back_emf_constant=[0.1, 0.05], resistance=[0.5, 1.0], inductance=[1e-3, 2e-3],
        bus_voltage=[48.0, 48.0], coulomb_friction=[0.01, 0.02], viscous_friction=[1e-4, 2e-4],
        current_limit=[5.0, 10.0], velocity_limit=[2.0, 1.0], spring_stiffness=[1000.0, 4000.0],
        position_lower=[-1.0, -2.0], position_upper=[1.0, 0.5])
    values.update(overrides)
    return ActuatorModel(**values)


def pack(fields: layout.Layout, **values):
    """`fields.pack(**values)` with every field not given NaN instead of 0."""
    vector = fields.pack(**values)
    for name, _ in fields.fields:
        if name not in values:
            vector[fields.slice(name)] = np.nan
    return vector


def fix(system, context, **inputs):
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))


def updated(system, context):
    """The discrete state one tick's update leaves (the loops' forced unrestricted update,
    the same callback the simulator runs every period); `context` is not changed."""
    state = context.Clone().get_mutable_state()
    system.CalcForcedUnrestrictedUpdate(context, state)
    return state.get_discrete_state()


def step(system, context):
    """Apply one tick's update in place (what the simulator does at a tick)."""
    context.SetDiscreteState(updated(system, context))


def ports(system):
    inputs = {system.get_input_port(i).get_name(): system.get_input_port(i).size()
              for i in range(system.num_input_ports())}
    outputs = {system.get_output_port(i).get_name(): system.get_output_port(i).size()
               for i in range(system.num_output_ports())}
    return inputs, outputs
