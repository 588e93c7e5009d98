"""The joint-level controllers of the station: one Multi-Loop chain per driver rate.

Series-elastic joints (legs, waist, arm joint0..4) get impedance -> torque -> velocity ->
current at 5 kHz; the others position -> velocity -> current, grouped by their configured
period (neck and grippers at 5 kHz on their drivers, wrists and fingers at 500 Hz on the
brainstem, latched by a zero-order hold). The chains' voltages are gathered into the plant's
actuator order for the motor electrics.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import OutputPort
from pydrake.systems.primitives import MatrixGain, Multiplexer

from r2_drake import layout
from r2_drake.errors import ConfigError
from r2_drake.layout import Layout, selection_matrix
from r2_drake.model.actuation import ActuationConfig
from r2_drake.multiloop.config import ActuatorModel, MultiLoopGains
from r2_drake.multiloop.wiring import (
    RigidLoops,
    SeriesElasticLoops,
    add_rigid_loops,
    add_series_elastic_loops,
    connect_driver_signals,
)
from r2_drake.plant.drive_index import actuator_names
from r2_drake.plant.driver_sensors import DriverSensors, add_driver_sensors
from r2_drake.plant.fault_injector import FaultInjector, drive_channels
from r2_drake.station.config import StationConfig
from r2_drake.station.plant_side import PlantSide


@dataclasses.dataclass(frozen=True)
class Chain:
    name: str
    joint_names: tuple[str, ...]
    loops: SeriesElasticLoops | RigidLoops
    sensors: DriverSensors
    actuators: ActuatorModel  # the drives' model the loops were built with

    @property
    def series_elastic(self) -> bool:
        return isinstance(self.loops, SeriesElasticLoops)

    @property
    def desired_state_input(self):
        return self.loops.outer.get_desired_state_input_port()


def _actuator_model(plant, names, actuation: ActuationConfig) -> ActuatorModel:
    lower, upper = [], []
    for name in names:
        joint = plant.get_joint_actuator(plant.GetJointActuatorByName(name).index()).joint()
        lower.append(joint.position_lower_limits()[0])
        upper.append(joint.position_upper_limits()[0])
    return ActuatorModel.from_groups([actuation.group_of(n) for n in names],
                                     position_lower=lower, position_upper=upper)


def add_joint_control(builder, side: PlantSide, config: StationConfig,
                      actuation: ActuationConfig, gains: MultiLoopGains,
                      series_elastic_names) -> tuple[list[Chain], OutputPort, OutputPort]:
    """All chains, wired to their sensors and, through one gather, to the motor electrics;
    returns them, the bridge voltages and the bridges' open flags in the plant's actuator
    order (as the drives command them)."""
    plant = side.plant
    actuated = actuator_names(plant)
    elastic = [n for n in series_elastic_names]
    rigid = [n for n in actuated if n not in set(elastic)]
    by_period: dict[float, list[str]] = {}
    for name in rigid:
        period = gains.for_groups([actuation.group_name_of(name)])[0].position.period
        by_period.setdefault(period, []).append(name)
    chains = []
    if elastic:
        chains.append(_chain(builder, side, config, actuation, gains, "series_elastic", elastic,
                             series_elastic=True))
    for period, names in sorted(by_period.items()):
        chains.append(_chain(builder, side, config, actuation, gains,
                             f"rigid_{round(1.0 / period)}hz", names, series_elastic=False))
    order = [name for chain in chains for name in chain.joint_names]
    for chain in chains:  # each drive's plausibility check reads the voltage it applied
        applied = builder.AddNamedSystem(f"{chain.name}/applied_voltage", MatrixGain(
            selection_matrix(list(chain.joint_names), actuated)))
        builder.Connect(side.electrics.get_applied_voltage_output_port(),
                        applied.get_input_port())
        builder.Connect(applied.get_output_port(),
                        chain.loops.current.get_applied_voltage_input_port())
    for i, fault in enumerate(config.faults):
        if fault.signal != "load_cell" and fault.joint not in order:
            raise ConfigError(f"faults[{i}].joint = {fault.joint!r} is not a driven joint of "
                              f"the {config.robot.variant} robot; allowed: {order}")
    electrics = side.electrics
    voltage = _gather(builder, "voltage", [c.loops.voltage for c in chains], chains, actuated)
    bridge_open = _gather(builder, "bridge_open", [c.loops.bridge_open for c in chains],
                          chains, actuated)
    bridges = Layout((("bridge", len(actuated)),))  # bridge faults: between drive and winding
    builder.Connect(with_faults(builder, "bridge_voltage", "bridge", voltage, bridges, actuated,
                                config, kinds=("stuck",)),
                    electrics.get_bridge_voltage_input_port())
    builder.Connect(with_faults(builder, "bridge_open", "bridge", bridge_open, bridges,
                                actuated, config, kinds=("open",)),
                    electrics.get_bridge_open_input_port())
    return chains, voltage, bridge_open


def _gather(builder, name, ports, chains, actuated) -> OutputPort:
    """The chains' `ports` (one value per joint, chain order) in the plant's actuator order."""
    gather = builder.AddNamedSystem(
        f"{name}_gather", Multiplexer([len(chain.joint_names) for chain in chains]))
    for i, port in enumerate(ports):
        builder.Connect(port, gather.get_input_port(i))
    order = [name for chain in chains for name in chain.joint_names]
    permute = builder.AddNamedSystem(
        f"{name}_to_actuators", MatrixGain(selection_matrix(actuated, order)))
    builder.Connect(gather.get_output_port(0), permute.get_input_port())
    return permute.get_output_port()


def _chain(builder, side, config, actuation, gains, prefix, names, *, series_elastic) -> Chain:
    groups = [actuation.group_name_of(n) for n in names]
    model = _actuator_model(side.plant, names, actuation)
    sensors = add_driver_sensors(
        builder, side.plant, side.electrics.get_motor_current_output_port(), prefix, names,
        actuation=actuation, config=config.plant.sensors, series_elastic=series_elastic)
    if series_elastic:
        loops = add_series_elastic_loops(builder, gains.for_groups(groups), model,
                                         prefix=prefix, latch=False)
    else:
        period = gains.for_groups(groups[:1])[0].position.period
        latch = not np.isclose(period, config.plant.multibody.time_step)
        loops = add_rigid_loops(builder, gains.for_groups(groups), model, prefix=prefix,
                                latch=latch)
    vectors = {"sensed": (sensors.linear.sensed, layout.sensed(len(names), series_elastic)),
               "encoder": (sensors.encoder.get_encoder_output_port(),
                           layout.encoder(len(names))),
               "phase_currents": (sensors.phases.get_phase_currents_output_port(),
                                  layout.phase_currents(len(names)))}
    seen = {key: with_faults(builder, prefix, key, port, fields, names, config)
            for key, (port, fields) in vectors.items()}
    connect_driver_signals(builder, loops, sensed=seen["sensed"], encoder=seen["encoder"],
                           phase_currents=seen["phase_currents"])
    return Chain(prefix, tuple(names), loops, sensors, model)


def with_faults(builder, prefix, key, port, fields, names, config: StationConfig,
                kinds=None):
    """`port` as the drives see it: through a FaultInjector where config.faults (of `kinds`,
    None: any) name one of its channels (a faulted encoder: all three of its fields) or
    config.fault_injection asks for one everywhere, else as it is."""
    rule = drive_channels(key, fields, names, kinds)
    if not (config.fault_injection or any(rule(fault) for fault in config.faults)):
        return port
    injector = builder.AddNamedSystem(f"{prefix}/{key}_faults", FaultInjector(
        fields.size, rule, names, config.faults, period=config.plant.multibody.time_step,
        seed=config.plant.sensors.seed))
    builder.Connect(port, injector.get_healthy_input_port())
    return injector.get_faulted_output_port()
