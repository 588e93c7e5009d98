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

In velocity mode a series-elastic joint's measured spring torque is fed forward as current
(`_add_load_feedforward`). Every run starts at rest in the static equilibrium under gravity
(`_set_initial`). Plus the optional `external_torque` [N m] on the link, or (`locked`) the
link held at its start angle by a stiff clamp, as a calibration fixture holds it. Gravity
compensation in impedance mode is `StandGravity` (exact). A signal is a (ticks, size)
array sampled at the plant period (held in between) or a constant vector. The plant is
discrete at the electrics period; a loop running slower (wrists, fingers at 500 Hz) gets a
`VoltageLatch` on its voltage, which adds one plant step of delay.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from r2_drake import layout
from r2_drake.errors import ConfigError
from r2_drake.joint_bench.stand import StandJoint, add_stand
from r2_drake.joint_bench.stand_gravity import StandGravity
from r2_drake.model.actuation import ActuationConfig, ActuatorGroup
from r2_drake.multiloop import ActuatorModel, CurrentLoop, VelocityLoop
from r2_drake.multiloop.voltage_latch import VoltageLatch
from r2_drake.multiloop.wiring import (
    add_rigid_loops,
    add_series_elastic_loops,
    connect_driver_signals,
)
from r2_drake.plant.config import PlantConfig
from r2_drake.plant.driver_sensors import add_driver_sensors
from r2_drake.plant.motor_electrics import MotorElectrics

CLAMP_STIFFNESS = 100.0  # a locked link's clamp, in spring stiffnesses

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
    latch: VoltageLatch | None
    voltage: object  # OutputPort: the (held) voltage
    load_feedforward: bool  # the measured spring torque's current is added to the command


@dataclasses.dataclass
class Record:
    """Logged signals of one run: `time` [s] and one (ticks, size) array per name."""

    time: np.ndarray
    signals: dict[str, np.ndarray]

    def __getitem__(self, name) -> np.ndarray:
        return self.signals[name]


def _check_signals(stand: StandJoint, mode: str, signals: dict) -> None:
    """`mode` known, fit for the joint, and given exactly its signals: a bench run that
    cannot mean what it says stops before it is built."""
    if mode not in MODE_INPUTS:
        raise ConfigError(f"mode {mode!r} unknown; allowed: {list(MODE_INPUTS)}")
    if mode == "impedance" and not stand.series_elastic:
        raise ConfigError(f"joint {stand.name!r} has no series spring; the torque and "
                          "impedance tests need a series-elastic joint")
    if mode == "position" and stand.series_elastic:
        raise ConfigError(f"joint {stand.name!r} is series-elastic; the position loop "
                          "serves the rigid joints (paper II-C)")
    missing = set(MODE_INPUTS[mode]) - set(signals)
    unknown = set(signals) - set(MODE_INPUTS[mode]) - {"external_torque"}
    if missing or unknown:
        raise ConfigError(f"mode {mode!r} needs signals {list(MODE_INPUTS[mode])} "
                          f"(+ external_torque); missing {sorted(missing)}, "
                          f"unknown {sorted(unknown)}")


class _SignalSources:
    """The driven signals (module docstring) as sources into `builder`, each logged under
    its name in `logs`."""

    def __init__(self, builder, signals: dict, period: float, logs: dict):
        self.builder, self.signals, self.period, self.logs = builder, signals, period, logs

    def drive(self, name, port):
        """Signal `name` into `port`: a constant, or held at the plant period."""
        builder = self.builder
        value = np.asarray(self.signals[name], dtype=float)
        if value.ndim == 1:
            source = builder.AddSystem(ConstantVectorSource(value))
        else:
            times = self.period * np.arange(value.shape[0])
            source = builder.AddSystem(TrajectorySource(
                PiecewisePolynomial.ZeroOrderHold(times, value.T)))
        builder.Connect(source.get_output_port(), port)
        self.logs[name] = source.get_output_port()

    def drive_fields(self, fields: layout.Layout, driven, port):
        """The signals `driven` placed (C++ gain) in their fields of a `fields` vector;
        the vector into `port` (a loop's bundle input), every other field 0."""
        builder = self.builder
        place = builder.AddSystem(MatrixGain(np.hstack(
            [np.asarray(fields.selector(name)).T for name in driven])))
        if len(driven) == 1:
            self.drive(driven[0], place.get_input_port())
        else:
            gather = builder.AddSystem(Multiplexer(
                [fields.selector(name).shape[0] for name in driven]))
            for i, name in enumerate(driven):
                self.drive(name, gather.get_input_port(i))
            builder.Connect(gather.get_output_port(0), place.get_input_port())
        builder.Connect(place.get_output_port(), port)


def _add_loggers(builder, logs: dict, log, mode: str, period: float) -> dict:
    """A logger per name in `log` (and `state`), at the plant period. Only what is asked:
    a logged loop output is re-evaluated after every update."""
    unknown = set(log) - set(logs)
    if unknown:
        raise ValueError(f"log names {sorted(unknown)} unknown in mode {mode!r}; "
                         f"allowed: {sorted(logs)}")
    return {name: LogVectorOutput(logs[name], builder, period)
            for name in dict.fromkeys(("state", *log))}


class StandDiagram:
    """Builds and runs one bench configuration (see the module docstring).

    `log` names the signals to record (always `state`, the plant's [q, v]): any driven
    signal, or state, voltage, motor_current, voltage_saturated, position_measured,
    the drivers' sensed, encoder and phase_currents vectors (`layout`),
    hardstop_active (not in current mode), and in impedance mode torque_desired,
    feedback_torque, feedback_saturated, torque_measured, gravity_torque.
    """

    def __init__(self, stand: StandJoint, *, mode: str, gains, actuation: ActuationConfig,
                 plant_config: PlantConfig, signals: dict, initial_angle: float,
                 log=("state",), model_group: ActuatorGroup | None = None,
                 locked: bool = False):
        _check_signals(stand, mode, signals)
        self.stand, self.period = stand, plant_config.electrics.period
        builder = DiagramBuilder()
        self.plant, self.electrics = self._add_plant(builder, actuation, plant_config)
        driver, linear = self._add_sensors(builder, actuation, plant_config)
        self.model_group = model_group or stand.group
        logs = {"state": self.plant.get_state_output_port(), **driver,
                "motor_current": self.electrics.get_motor_current_output_port(),
                "voltage_saturated": self.electrics.get_voltage_saturated_output_port(),
                "position_measured": linear.position_measured}
        sources = _SignalSources(builder, signals, self.period, logs)
        loops = self._add_loops(builder, mode, gains, driver, linear, sources)
        if loops.velocity is not None:
            logs["hardstop_active"] = loops.velocity.get_hardstop_active_output_port()
        builder.Connect(loops.voltage, self.electrics.get_bridge_voltage_input_port())
        logs["voltage"] = loops.voltage
        self.loops = loops
        self._add_link_load(builder, signals, locked, initial_angle, sources)
        self._loggers = _add_loggers(builder, logs, log, mode, self.period)
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self._set_initial(initial_angle)

    def _add_plant(self, builder, actuation, plant_config):
        """The stand's plant, discrete at the electrics period, and the motor electrics
        between the loops' voltage and its actuation: (plant, electrics)."""
        plant = builder.AddSystem(MultibodyPlant(self.period))
        add_stand(plant, self.stand, actuation)
        plant.Finalize()
        electrics = builder.AddSystem(MotorElectrics(plant, actuation=actuation,
                                                     config=plant_config.electrics))
        builder.Connect(plant.get_state_output_port(), electrics.get_state_input_port())
        builder.Connect(electrics.get_actuation_output_port(),
                        plant.get_actuation_input_port())
        return plant, electrics

    def _add_sensors(self, builder, actuation, plant_config):
        """The station's driver sensors, so the loops read what they read on the robot:
        (the drivers' signals by name, as the loops take them; the linear sensors)."""
        # `linear.sensed` in `layout.sensed` order.
        driver_sensors = add_driver_sensors(
            builder, self.plant, self.electrics.get_motor_current_output_port(), "stand",
            [self.stand.name], actuation=actuation, config=plant_config.sensors,
            series_elastic=self.stand.series_elastic)
        linear = driver_sensors.linear
        driver = dict(sensed=linear.sensed,
                      encoder=driver_sensors.encoder.get_encoder_output_port(),
                      phase_currents=driver_sensors.phases.get_phase_currents_output_port())
        return driver, linear

    def _add_loops(self, builder, mode, gains, driver, linear, sources):
        """The loops of `mode` (module docstring) on the drivers' signals, the outermost
        loop's inputs driven by the mode's signals."""
        stand = self.stand
        model = ActuatorModel.from_groups([self.model_group], position_lower=[stand.lower],
                                          position_upper=[stand.upper])
        latch = gains.current.period != self.period
        if mode == "impedance":
            loops = add_series_elastic_loops(builder, [gains], model, latch=latch)
            connect_driver_signals(builder, loops, **driver)
            sources.drive("desired_state", loops.impedance.get_desired_state_input_port())
            self._connect_dynamics(builder, loops, linear, stand, self.plant, sources.logs,
                                   sources.drive)
        elif mode == "position":
            loops = add_rigid_loops(builder, [gains], model, latch=latch)
            connect_driver_signals(builder, loops, **driver)
            sources.drive("desired_state", loops.position.get_desired_state_input_port())
        else:
            loops = self._inner_loops(builder, gains, model, mode, latch, stand, driver,
                                      self.model_group)
            if mode == "current":
                sources.drive_fields(layout.velocity(1), MODE_INPUTS["current"],
                                     loops.current.get_current_command_input_port())
            else:
                sources.drive_fields(layout.velocity_command(1, stand.series_elastic),
                                     MODE_INPUTS["velocity"],
                                     loops.velocity.get_velocity_command_input_port())
        return loops

    def _add_link_load(self, builder, signals, locked, angle, sources):
        """What acts on the link beside gravity: the calibration clamp at `angle` [rad]
        (`locked`), or the driven external_torque, or neither."""
        plant = self.plant
        if locked and "external_torque" in signals:
            raise ValueError("a locked link takes no external_torque (the clamp holds it)")
        if locked:
            self._add_clamp(builder, plant, self.stand, angle)
        if "external_torque" in signals:
            # A torque on the link moves motor and spring coordinates alike: J^T = [1, 1].
            spread = builder.AddSystem(MatrixGain(np.ones((plant.num_velocities(), 1))))
            builder.Connect(spread.get_output_port(),
                            plant.get_applied_generalized_force_input_port())
            sources.drive("external_torque", spread.get_input_port())

    @staticmethod
    def _add_clamp(builder, plant, stand, angle):
        """The link held at `angle` [rad] by a torsional clamp to the world: stiffness
        CLAMP_STIFFNESS times the spring's, critically damped on the link's inertia (C++
        gains on the state, into the applied generalized force, [1, 1] as any link torque).
        Stiff enough that the link moves 1 % of the spring's deflection; its mode stays far
        below the plant's explicit-force limit 2 / T (`models/README.md`, "Identification")."""
        k = CLAMP_STIFFNESS * stand.group.spring_stiffness
        d = 2.0 * np.sqrt(k * stand.link_inertia)
        nq = plant.num_positions()
        gain = np.zeros((plant.num_velocities(), plant.num_multibody_states()))
        gain[:, :nq] = -k
        gain[:, nq:] = -d
        clamp = builder.AddNamedSystem("clamp", MatrixGain(gain))
        hold = builder.AddSystem(ConstantVectorSource(np.full(plant.num_velocities(), k * angle)))
        total = builder.AddSystem(Adder(2, plant.num_velocities()))
        builder.Connect(plant.get_state_output_port(), clamp.get_input_port())
        builder.Connect(clamp.get_output_port(), total.get_input_port(0))
        builder.Connect(hold.get_output_port(), total.get_input_port(1))
        builder.Connect(total.get_output_port(), plant.get_applied_generalized_force_input_port())

    @staticmethod
    def _inner_loops(builder, gains, model, mode, latch, stand, driver, model_group):
        """CurrentLoop (and, in velocity mode, the VelocityLoop feeding it) on their own,
        reading the drivers' signals."""
        series_elastic = stand.series_elastic
        current = builder.AddNamedSystem("current_loop", CurrentLoop(
            [gains.current], model, series_elastic=series_elastic))
        builder.Connect(driver["sensed"], current.get_sensed_input_port())
        builder.Connect(driver["encoder"], current.get_encoder_input_port())
        builder.Connect(driver["phase_currents"], current.get_phase_currents_input_port())
        velocity = None
        if mode == "velocity":
            velocity = builder.AddNamedSystem("velocity_loop", VelocityLoop(
                [gains.velocity], model, series_elastic=series_elastic))
            command = velocity.get_bundle_output_port()
            if series_elastic:
                command = StandDiagram._add_load_feedforward(builder, model_group, command,
                                                             velocity.layout, driver["sensed"])
            builder.Connect(command, current.get_current_command_input_port())
            builder.Connect(driver["sensed"], velocity.get_sensed_input_port())
            builder.Connect(driver["encoder"], velocity.get_encoder_input_port())
        # The voltage field of the bundle, selected in C++ (as `wiring` does).
        select = builder.AddNamedSystem("voltage", MatrixGain(current.layout.selector("voltage")))
        builder.Connect(current.get_bundle_output_port(), select.get_input_port())
        voltage, hold = select.get_output_port(), None
        if latch:
            hold = builder.AddSystem(VoltageLatch(current.period, 1))
            builder.Connect(voltage, hold.get_input_port())
            voltage = hold.get_output_port()
        return InnerLoops(velocity=velocity, current=current, latch=hold, voltage=voltage,
                          load_feedforward=velocity is not None and series_elastic)

    @staticmethod
    def _add_load_feedforward(builder, group, command, fields, sensed):
        """`command` (the VelocityLoop's bundle) plus, in its current_desired field, the
        current whose torque balances the measured spring torque, k_s deflection / (N k_t)
        (a C++ gain and adder). Without it the link's inertia, reacting through the spring,
        loads the motor several times harder than its friction does on the heavy links
        (waist, leg joint1, shoulder joint1), and the test would measure that instead. The
        figures are the controllers' (`group`)."""
        gain = builder.AddSystem(MatrixGain(
            group.spring_stiffness / (group.gear_ratio * group.torque_constant)
            * fields.selector("current_desired").T
            @ layout.sensed(1, series_elastic=True).selector("spring_deflection")))
        total = builder.AddSystem(Adder(2, fields.size))
        builder.Connect(sensed, gain.get_input_port())
        builder.Connect(command, total.get_input_port(0))
        builder.Connect(gain.get_output_port(), total.get_input_port(1))
        return total.get_output_port()

    @staticmethod
    def _connect_dynamics(builder, loops, linear, stand, plant, logs, drive):
        """RoboDyn's inputs (driven) and the stand's gravity into the ImpedanceLoop's
        `dynamics` (`layout.dynamics` order, gathered in C++)."""
        gravity = builder.AddSystem(StandGravity(stand, plant.gravity_field().gravity_vector()))
        builder.Connect(linear.position_measured, gravity.get_position_measured_input_port())
        fields = layout.dynamics(1).fields
        dynamics = builder.AddSystem(Multiplexer([size for _, size in fields]))
        for i, (name, _) in enumerate(fields):
            if name == "gravity_torque":
                builder.Connect(gravity.get_gravity_torque_output_port(),
                                dynamics.get_input_port(i))
            else:
                drive(name, dynamics.get_input_port(i))
        builder.Connect(dynamics.get_output_port(0), loops.impedance.get_dynamics_input_port())
        logs.update(torque_desired=loops.impedance.get_torque_desired_output_port(),
                    feedback_torque=loops.impedance.get_feedback_torque_output_port(),
                    feedback_saturated=loops.impedance.get_feedback_saturated_output_port(),
                    torque_measured=linear.torque_measured,
                    gravity_torque=gravity.get_gravity_torque_output_port())

    def _set_initial(self, angle):
        """The joint at rest at `angle` in its static equilibrium under gravity: the spring
        deflected by the load's weight, the winding carrying the current whose torque holds
        it, and every loop's state where, at zero error, it commands that current and torque
        (a drive switched on holding its load). Started with the loops at 0 instead, the
        pre-deflected spring back-drives the unpowered motor: a -25 rad/s motor-speed jolt
        on an arm shoulder joint that rings through the first test second."""
        root = self.simulator.get_mutable_context()
        stand, plant, group, loops = self.stand, self.plant, self.stand.group, self.loops
        tau_g = stand.gravity_torque(angle, plant.gravity_field().gravity_vector())
        context = plant.GetMyMutableContextFromRoot(root)
        if stand.series_elastic:
            deflection = tau_g / group.spring_stiffness  # link = motor + deflection
            plant.SetPositions(context, [angle - deflection, deflection])
        else:
            plant.SetPositions(context, [angle])
        holding = np.array([-tau_g])  # N m, joint side, what the motor applies
        current = holding / (group.gear_ratio * group.torque_constant)
        load = getattr(loops, "load_feedforward", False)  # it carries the whole holding current
        for system, held in ((self.electrics, current), (loops.current, current),
                             (loops.velocity, 0.0 * current if load else current)):
            if system is not None:
                system.set_initial_current(system.GetMyMutableContextFromRoot(root), held)
        for loop in (getattr(loops, "torque", None), getattr(loops, "impedance", None)):
            if loop is not None:
                loop.set_initial_torque(loop.GetMyMutableContextFromRoot(root), holding)
        if loops.latch is not None:  # the bridge voltage that holds the current at rest
            loops.latch.set_held(loops.latch.GetMyMutableContextFromRoot(root),
                                       group.resistance * current)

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
