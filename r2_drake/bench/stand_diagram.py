"""The bench diagram: stand plant + MotorElectrics + sensors + the Multi-Loop loops of a mode.

Modes (which loops run; the named signals drive the outermost loop's inputs):

    current    CurrentLoop                                         current_desired
    velocity   VelocityLoop -> CurrentLoop                         motor_velocity_desired,
                                                                   motor_acceleration_desired
    impedance  ImpedanceLoop -> TorqueLoop -> VelocityLoop -> CurrentLoop
               (series-elastic joints)                             desired_state, stiffness,
                                                                   damping, torque_limit,
                                                                   torque_feedforward
    position   PositionLoop -> VelocityLoop -> CurrentLoop
               (rigid joints, paper II-C)                          desired_state

plus the optional `external_torque` [N m] on the link. Gravity compensation in impedance
mode is `StandGravity` (exact). A signal is a (ticks, size) array sampled at the plant
period (held in between) or a constant vector. The plant is discrete at the electrics
period; a loop running slower (wrists, fingers at 500 Hz) gets a ZeroOrderHold on its
voltage, which adds one plant step of delay.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from r2_drake.bench.stand import StandJoint, add_stand
from r2_drake.bench.stand_gravity import StandGravity
from r2_drake.model.actuation import ActuationConfig
from r2_drake.multiloop import ActuatorModel, CurrentLoop, VelocityLoop
from r2_drake.multiloop.wiring import add_rigid_loops, add_series_elastic_loops
from r2_drake.plant.config import PlantConfig
from r2_drake.plant.link_position_sensor import LinkPositionSensor
from r2_drake.plant.motor_electrics import MotorElectrics
from r2_drake.plant.motor_encoder import MotorEncoder
from r2_drake.plant.phase_current_sensor import PhaseCurrentSensor
from r2_drake.plant.spring_deflection_sensor import SpringDeflectionSensor

MODE_INPUTS = {
    "current": ("current_desired",),
    "velocity": ("motor_velocity_desired", "motor_acceleration_desired"),
    "impedance": ("desired_state", "stiffness", "damping", "torque_limit",
                  "torque_feedforward"),
    "position": ("desired_state",),
}


@dataclasses.dataclass(frozen=True)
class InnerLoops:
    """The current (and velocity) loop of the current and velocity modes."""

    velocity: VelocityLoop | None
    current: CurrentLoop
    voltage: object  # OutputPort: the (held) voltage


@dataclasses.dataclass
class Record:
    """Logged signals of one run: `time` [s] and one (ticks, size) array per name."""

    time: np.ndarray
    signals: dict[str, np.ndarray]

    def __getitem__(self, name) -> np.ndarray:
        return self.signals[name]


class StandDiagram:
    """Builds and runs one bench configuration (see the module docstring).

    `log` names the signals to record (always `state`, the plant's [q, v]): any driven
    signal, or state, voltage, motor_current, voltage_saturated, position_measured,
    hardstop_active (not in current mode), and in impedance mode torque_desired,
    feedback_torque, feedback_saturated, torque_measured, gravity_torque.
    """

    def __init__(self, stand: StandJoint, *, mode: str, gains, actuation: ActuationConfig,
                 plant_config: PlantConfig, signals: dict, initial_angle: float,
                 log=("state",)):
        if mode not in MODE_INPUTS:
            raise ValueError(f"mode {mode!r} unknown; allowed: {list(MODE_INPUTS)}")
        if mode == "impedance" and not stand.series_elastic:
            raise ValueError(f"joint {stand.name!r} has no series spring; the torque and "
                             "impedance tests need a series-elastic joint")
        if mode == "position" and stand.series_elastic:
            raise ValueError(f"joint {stand.name!r} is series-elastic; the position loop "
                             "serves the rigid joints (paper II-C)")
        missing = set(MODE_INPUTS[mode]) - set(signals)
        unknown = set(signals) - set(MODE_INPUTS[mode]) - {"external_torque"}
        if missing or unknown:
            raise ValueError(f"mode {mode!r} needs signals {list(MODE_INPUTS[mode])} "
                             f"(+ external_torque); missing {sorted(missing)}, "
                             f"unknown {sorted(unknown)}")
        self.stand, self.period = stand, plant_config.electrics.period
        builder = DiagramBuilder()
        plant = builder.AddSystem(MultibodyPlant(self.period))
        add_stand(plant, stand, actuation)
        plant.Finalize()
        self.plant = plant
        names, state = [stand.name], plant.get_state_output_port()
        sensors = plant_config.sensors

        def add(system):
            builder.AddSystem(system)
            if hasattr(system, "get_state_input_port"):
                builder.Connect(state, system.get_state_input_port())
            return system

        self.electrics = add(MotorElectrics(plant, actuation=actuation,
                                            config=plant_config.electrics))
        encoder = add(MotorEncoder(plant, names, actuation=actuation, config=sensors))
        link = add(LinkPositionSensor(plant, names, actuation=actuation, config=sensors))
        phases = add(PhaseCurrentSensor(plant, names, actuation=actuation, config=sensors))
        builder.Connect(self.electrics.get_actuation_output_port(),
                        plant.get_actuation_input_port())
        builder.Connect(self.electrics.get_motor_current_output_port(),
                        phases.get_motor_current_input_port())
        model = ActuatorModel.from_groups([stand.group], position_lower=[stand.lower],
                                          position_upper=[stand.upper])
        latch = gains.current.period != self.period
        logs = {"state": state,
                "motor_current": self.electrics.get_motor_current_output_port(),
                "voltage_saturated": self.electrics.get_voltage_saturated_output_port(),
                "position_measured": link.get_position_measured_output_port()}

        def drive(name, port):
            value = np.asarray(signals[name], dtype=float)
            if value.ndim == 1:
                source = builder.AddSystem(ConstantVectorSource(value))
            else:
                times = self.period * np.arange(value.shape[0])
                source = builder.AddSystem(TrajectorySource(
                    PiecewisePolynomial.ZeroOrderHold(times, value.T)))
            builder.Connect(source.get_output_port(), port)
            logs[name] = source.get_output_port()

        if mode == "impedance":
            loops = add_series_elastic_loops(builder, [gains], model, latch=latch)
            self._connect_outer(builder, loops, link, stand, plant, actuation, sensors, logs)
            for name in MODE_INPUTS["impedance"]:
                drive(name, loops.impedance.GetInputPort(name))
        elif mode == "position":
            loops = add_rigid_loops(builder, [gains], model, latch=latch)
            builder.Connect(link.get_position_measured_output_port(),
                            loops.position.get_position_measured_input_port())
            drive("desired_state", loops.position.get_desired_state_input_port())
        else:
            loops = self._inner_loops(builder, gains, model, mode, latch)
            if mode == "current":
                drive("current_desired", loops.current.get_current_desired_input_port())
            else:
                drive("motor_velocity_desired",
                      loops.velocity.get_motor_velocity_desired_input_port())
                drive("motor_acceleration_desired",
                      loops.velocity.get_motor_acceleration_desired_input_port())
        current = loops.current
        for port, source in ((current.get_phase_current_a_input_port(),
                              phases.get_phase_current_a_output_port()),
                             (current.get_phase_current_b_input_port(),
                              phases.get_phase_current_b_output_port()),
                             (current.get_electrical_angle_input_port(),
                              encoder.get_electrical_angle_output_port()),
                             (current.get_motor_velocity_input_port(),
                              encoder.get_motor_velocity_output_port())):
            builder.Connect(source, port)
        if loops.velocity is not None:
            builder.Connect(encoder.get_motor_position_output_port(),
                            loops.velocity.get_motor_position_input_port())
            builder.Connect(encoder.get_motor_velocity_output_port(),
                            loops.velocity.get_motor_velocity_input_port())
            logs["hardstop_active"] = loops.velocity.get_hardstop_active_output_port()
        builder.Connect(loops.voltage, self.electrics.get_bridge_voltage_input_port())
        logs["voltage"] = loops.voltage
        self.loops = loops
        if "external_torque" in signals:
            # A torque on the link moves motor and spring coordinates alike: J^T = [1, 1].
            spread = builder.AddSystem(MatrixGain(np.ones((plant.num_velocities(), 1))))
            builder.Connect(spread.get_output_port(),
                            plant.get_applied_generalized_force_input_port())
            drive("external_torque", spread.get_input_port())
        unknown = set(log) - set(logs)
        if unknown:
            raise ValueError(f"log names {sorted(unknown)} unknown in mode {mode!r}; "
                             f"allowed: {sorted(logs)}")
        # Log only what is asked: a logged loop output is re-evaluated after every update.
        self._loggers = {name: LogVectorOutput(logs[name], builder, self.period)
                         for name in dict.fromkeys(("state", *log))}
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self._set_initial(initial_angle)

    @staticmethod
    def _inner_loops(builder, gains, model, mode, latch):
        """CurrentLoop (and, in velocity mode, the VelocityLoop feeding it) on their own."""
        current = builder.AddNamedSystem("current_loop", CurrentLoop([gains.current], model))
        velocity = None
        if mode == "velocity":
            velocity = builder.AddNamedSystem("velocity_loop",
                                              VelocityLoop([gains.velocity], model))
            builder.Connect(velocity.get_current_desired_output_port(),
                            current.get_current_desired_input_port())
        voltage = current.get_voltage_output_port()
        if latch:
            hold = builder.AddSystem(ZeroOrderHold(current.period, 1))
            builder.Connect(voltage, hold.get_input_port())
            voltage = hold.get_output_port()
        return InnerLoops(velocity=velocity, current=current, voltage=voltage)

    @staticmethod
    def _connect_outer(builder, loops, link, stand, plant, actuation, sensors, logs):
        """Spring sensor, link sensor and the stand's gravity into impedance and torque."""
        spring = builder.AddSystem(SpringDeflectionSensor(
            plant, [stand.name], actuation=actuation, config=sensors))
        builder.Connect(plant.get_state_output_port(), spring.get_state_input_port())
        gravity = builder.AddSystem(StandGravity(stand, plant.gravity_field().gravity_vector()))
        position = link.get_position_measured_output_port()
        velocity = link.get_velocity_measured_output_port()
        for source, port in (
                (spring.get_spring_deflection_output_port(),
                 loops.torque.get_spring_deflection_input_port()),
                (velocity, loops.torque.get_velocity_measured_input_port()),
                (position, gravity.get_position_measured_input_port()),
                (gravity.get_gravity_torque_output_port(),
                 loops.impedance.get_gravity_torque_input_port()),
                (position, loops.impedance.get_position_measured_input_port()),
                (velocity, loops.impedance.get_velocity_measured_input_port())):
            builder.Connect(source, port)
        logs.update(torque_desired=loops.impedance.get_torque_desired_output_port(),
                    feedback_torque=loops.impedance.get_feedback_torque_output_port(),
                    feedback_saturated=loops.impedance.get_feedback_saturated_output_port(),
                    torque_measured=spring.get_torque_measured_output_port(),
                    gravity_torque=gravity.get_gravity_torque_output_port())

    def _set_initial(self, angle):
        """Link at `angle`, at rest, the spring deflected by the load's weight."""
        context = self.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())
        if self.stand.series_elastic:
            a, b = self.stand.gravity_torque_coefficients(
                self.plant.gravity_field().gravity_vector())
            deflection = (a * np.cos(angle) + b * np.sin(angle)) / self.stand.group.spring_stiffness
            self.plant.SetPositions(context, [angle - deflection, deflection])
        else:
            self.plant.SetPositions(context, [angle])

    def plant_context(self):
        return self.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())

    def run(self, duration: float) -> Record:
        """Initialize, simulate [0, duration] and return every logged signal."""
        self.simulator.Initialize()
        self.simulator.AdvanceTo(duration)
        context = self.simulator.get_context()
        signals = {name: logger.FindLog(context).data().T.copy()
                   for name, logger in self._loggers.items()}
        time = self._loggers["state"].FindLog(context).sample_times().copy()
        return Record(time=time, signals=signals)
