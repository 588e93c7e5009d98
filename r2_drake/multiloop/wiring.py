"""Adding a Multi-Loop chain to a DiagramBuilder with its internal connections made.

`add_series_elastic_loops` wires impedance -> torque -> velocity -> current; `add_rigid_loops`
wires position -> velocity -> current; each loop's bundle output feeds the next loop's first
input directly. `connect_driver_signals` connects the drivers' sensor vectors (`layout.sensed`,
the encoder's, the phase currents'); the caller connects RoboDyn's inputs, `voltage` (a C++
selection of the CurrentLoop bundle's voltage field) and `bridge_open` (its bridge_open
field). With `latch=True` a `VoltageLatch` (a zero-order hold sampling in the loops' update
phase) at the CurrentLoop's period holds both (for continuous or faster-stepping plants);
leave it False when the plant is discrete at that period (its step is the latch).
"""

import dataclasses
from collections.abc import Sequence

from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import MatrixGain

from r2_drake.multiloop.config import ActuatorModel, RigidJointGains, SeriesElasticGains
from r2_drake.multiloop.current_loop import CurrentLoop
from r2_drake.multiloop.impedance_loop import ImpedanceLoop
from r2_drake.multiloop.position_loop import PositionLoop
from r2_drake.multiloop.torque_loop import TorqueLoop
from r2_drake.multiloop.velocity_loop import VelocityLoop
from r2_drake.multiloop.voltage_latch import VoltageLatch


@dataclasses.dataclass(frozen=True)
class SeriesElasticLoops:
    """Left for the caller to connect: impedance desired_state and dynamics; the sensors
    (`connect_driver_signals`); `voltage` to the plant."""

    impedance: ImpedanceLoop
    torque: TorqueLoop
    velocity: VelocityLoop
    current: CurrentLoop
    latch: VoltageLatch | None
    voltage: OutputPort  # [V] the bridge voltages (latched when latch)
    bridge_open: OutputPort  # 1.0 where the drive opened its bridge (latched when latch)

    @property
    def outer(self) -> ImpedanceLoop:
        return self.impedance


@dataclasses.dataclass(frozen=True)
class RigidLoops:
    """Left for the caller to connect: position desired_state; the sensors
    (`connect_driver_signals`); `voltage` to the plant."""

    position: PositionLoop
    velocity: VelocityLoop
    current: CurrentLoop
    latch: VoltageLatch | None
    voltage: OutputPort
    bridge_open: OutputPort

    @property
    def outer(self) -> PositionLoop:
        return self.position


def connect_driver_signals(builder: DiagramBuilder, loops: SeriesElasticLoops | RigidLoops, *,
                           sensed: OutputPort, encoder: OutputPort,
                           phase_currents: OutputPort) -> None:
    """The drivers' sensor vectors into every loop of a chain that reads them."""
    readers = [loops.outer, loops.velocity, loops.current]
    if isinstance(loops, SeriesElasticLoops):
        readers.append(loops.torque)
    for loop in readers:
        builder.Connect(sensed, loop.get_sensed_input_port())
    builder.Connect(encoder, loops.velocity.get_encoder_input_port())
    builder.Connect(encoder, loops.current.get_encoder_input_port())
    builder.Connect(phase_currents, loops.current.get_phase_currents_input_port())


def _add_inner(builder, prefix, gains, actuators, latch, series_elastic):
    velocity = builder.AddNamedSystem(
        f"{prefix}/velocity_loop",
        VelocityLoop([g.velocity for g in gains], actuators, series_elastic=series_elastic))
    current = builder.AddNamedSystem(
        f"{prefix}/current_loop",
        CurrentLoop([g.current for g in gains], actuators, series_elastic=series_elastic,
                    coulomb_smoothing=[g.velocity.coulomb_smoothing_velocity for g in gains]))
    builder.Connect(velocity.get_bundle_output_port(), current.get_current_command_input_port())
    holds, signals = [], []
    for field in ("voltage", "bridge_open"):
        select = builder.AddNamedSystem(f"{prefix}/{field}",
                                        MatrixGain(current.layout.selector(field)))
        builder.Connect(current.get_bundle_output_port(), select.get_input_port())
        signals.append(select.get_output_port())
        if latch:
            holds.append(builder.AddNamedSystem(f"{prefix}/{field}_hold",
                                                VoltageLatch(current.period, actuators.size)))
            builder.Connect(signals[-1], holds[-1].get_input_port())
            signals[-1] = holds[-1].get_output_port()
    return velocity, current, holds[0] if holds else None, *signals


def add_series_elastic_loops(builder: DiagramBuilder, gains: Sequence[SeriesElasticGains],
                             actuators: ActuatorModel, *, prefix: str = "series_elastic",
                             latch: bool = False) -> SeriesElasticLoops:
    """Impedance -> torque -> velocity -> current for the joints of `gains` (one per joint)."""
    impedance = builder.AddNamedSystem(
        f"{prefix}/impedance_loop", ImpedanceLoop(
            [g.impedance for g in gains], [g.velocity.hardstop_deceleration for g in gains]))
    torque = builder.AddNamedSystem(
        f"{prefix}/torque_loop", TorqueLoop([g.torque for g in gains], actuators))
    velocity, current, hold, voltage, bridge_open = _add_inner(
        builder, prefix, gains, actuators, latch, series_elastic=True)
    builder.Connect(impedance.get_bundle_output_port(), torque.get_torque_command_input_port())
    builder.Connect(torque.get_bundle_output_port(), velocity.get_velocity_command_input_port())
    return SeriesElasticLoops(impedance, torque, velocity, current, hold, voltage, bridge_open)


def add_rigid_loops(builder: DiagramBuilder, gains: Sequence[RigidJointGains],
                    actuators: ActuatorModel, *, prefix: str = "rigid",
                    latch: bool = False) -> RigidLoops:
    """Position -> velocity -> current for the joints of `gains` (one rate per call)."""
    position = builder.AddNamedSystem(
        f"{prefix}/position_loop", PositionLoop(
            [g.position for g in gains], actuators,
            [g.velocity.hardstop_deceleration for g in gains]))
    velocity, current, hold, voltage, bridge_open = _add_inner(
        builder, prefix, gains, actuators, latch, series_elastic=False)
    builder.Connect(position.get_bundle_output_port(),
                    velocity.get_velocity_command_input_port())
    return RigidLoops(position, velocity, current, hold, voltage, bridge_open)
