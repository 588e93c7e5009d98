"""Builds the whole R2 station from a StationConfig: plant side, Multi-Loop, RoboDyn.

The station is one Diagram with exported, named ports (the table in
`r2_drake.station.ports`). `add_station` adds it to a caller's DiagramBuilder (a simulation
connects its visualizer and loggers to the ports before building); `build_station` returns
it on its own. With `drive_commands: robodyn` (default) RoboDyn is inside and the station's
inputs are its commands (`monitor_command`, `dynamics_command`); with `external` the station
holds no RoboDyn and its inputs are the drives' 50 Hz packet (`drive_packet.PACKET`). Either
way RoboDyn is wired by `connect_robodyn`. `Station.initialize` sets the start: posture,
grasp, the springs deflected by the posture's load (`rest.py`), and the commands equal to
the posture; `Station.simulator` does the whole start sequence. A supervisor commands it
through `r2_drake.station.supervisor.Supervisor`.
"""

import dataclasses

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
    InputPort,
    OutputPort,
    PortDataType,
)

from r2_drake.model.actuation import load_actuation
from r2_drake.model.actuation_overlay import overlaid
from r2_drake.model.posture import link_angles, set_link_angles
from r2_drake.multiloop.config import load_multiloop_gains
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.station.brainstem import (
    ROBODYN_COMMANDS,
    RoboDyn,
    add_robodyn,
    build_models,
    connect_robodyn,
)
from r2_drake.station.config import StationConfig
from r2_drake.station.drive_packet import DrivePacket, add_drive_packet
from r2_drake.station.joint_control import Chain, add_joint_control
from r2_drake.station.plant_side import PlantSide, add_plant_side
from r2_drake.station.ports import export_sensing, port_specs
from r2_drake.station.rest import holding_torques, motor_torques, preload_springs


@dataclasses.dataclass(frozen=True)
class Station:
    """The station subsystem of a caller's diagram and its start sequence. Callers connect to
    its ports (`port`, `input`, `columns`) and command it through `Supervisor` (or, with
    `drive_commands: external`, through the packet inputs); `side`, `chains`, `packet` and
    `robodyn` are its insides, for the station package."""

    config: StationConfig
    diagram: Diagram
    side: PlantSide
    chains: tuple[Chain, ...]
    packet: DrivePacket
    robodyn: RoboDyn | None  # None: drive_commands external
    port_columns: dict[str, tuple[str, ...]]  # vector outputs
    input_columns: dict[str, tuple[str, ...]]  # vector inputs

    @property
    def plant(self):
        """The station's MultibodyPlant (for reading poses and frames in its context)."""
        return self.side.plant

    @property
    def scene_graph(self):
        return self.side.scene_graph

    @property
    def world(self):
        """What the world config built: handrails (grasp targets), whiteboard, ..."""
        return self.side.world

    def port(self, name: str) -> OutputPort:
        """The exported output port `name` (see `r2_drake.station.ports`)."""
        return self.diagram.GetOutputPort(name)

    def input(self, name: str) -> InputPort:
        """The exported input port `name` (see `r2_drake.station.ports`)."""
        if not self.diagram.HasInputPort(name):
            inputs = [self.diagram.get_input_port(i).get_name()
                      for i in range(self.diagram.num_input_ports())]
            raise ValueError(f"station input {name!r}: the {self.config.drive_commands!r} "
                             f"station has the inputs {inputs}")
        return self.diagram.GetInputPort(name)

    def columns(self, name: str) -> tuple[str, ...]:
        """The names of the vector port `name`'s entries (an output, else an input)."""
        if name in self.port_columns:
            return self.port_columns[name]
        return self.input_columns[name]

    def connect_input(self, builder: DiagramBuilder, source: OutputPort, name: str) -> None:
        """`builder.Connect(source, self.input(name))`, refused with the port, the size
        expected and its columns when `source` has another size."""
        port = self.input(name)
        if source.get_data_type() == PortDataType.kVectorValued and source.size() != port.size():
            raise ValueError(f"station input {name!r} takes {port.size()} entries "
                             f"{list(self.columns(name))}; {source.get_name()!r} of "
                             f"{source.get_system().get_name()!r} has {source.size()}")
        builder.Connect(source, port)

    def read(self, root_context, name: str) -> np.ndarray:
        """The output `name` now, in the context of the diagram that holds the station."""
        return np.array(self.port(name).Eval(self.diagram.GetMyContextFromRoot(root_context)),
                        copy=True)

    def read_named(self, root_context, name: str) -> dict[str, float]:
        """`read` by column name."""
        return dict(zip(self.columns(name), map(float, self.read(root_context, name)),
                        strict=True))

    def chain(self, name: str) -> Chain:
        return next(c for c in self.chains if c.name == name)

    def initialize(self, root_context, posture: dict[str, float] | None = None) -> None:
        """Posture (the config's unless given) and grasp at t = 0, at rest: the springs
        deflected by the load; RoboDyn's commands (if it is inside) start at the posture.
        ValueError naming the port if an external-mode station's packet input is open."""
        self._check_inputs_connected(root_context)
        robot = self.config.robot
        plant, welds = self.plant, self.side.welds
        plant_context = plant.GetMyMutableContextFromRoot(root_context)
        posture = dict(robot.initial_posture) if posture is None else posture
        set_link_angles(plant, plant_context, posture, self.side.r2)
        welds.release_all(plant, plant_context)
        latch = self.side.latch
        if latch is not None:
            for gripper in latch.grippers:
                latch.set_held(latch.GetMyMutableContextFromRoot(root_context), gripper, None)
        if robot.floating and robot.initial_grasp:
            _place_on_target(self, plant_context, robot.base_frame, robot.initial_grasp)
            welds.set_grasp(plant, plant_context, robot.base_frame, robot.initial_grasp)
            if latch is not None:
                latch.set_held(latch.GetMyMutableContextFromRoot(root_context),
                               robot.base_frame, self._target_index(robot.initial_grasp))
        preload_springs(plant, plant_context, self.holding_torques(root_context))
        if self.robodyn is not None:
            self.initialize_robodyn(self.robodyn, root_context)

    def initialize_robodyn(self, robodyn: RoboDyn, root_context) -> None:
        """A RoboDyn (this station's, or one wired outside it) at the posture set in
        `root_context`: commands at the link angles, rooted at the config's base."""
        plant = self.plant
        plant_context = plant.GetMyContextFromRoot(root_context)
        angles = link_angles(plant, plant_context, self.side.r2)
        q = np.array([angles[name] for name in robodyn.manager.joint_names()])
        base = self.config.robot.base_frame
        X_WB = plant.GetFrameByName(base, self.side.r2).CalcPoseInWorld(plant_context)
        g_B = X_WB.rotation().inverse() @ plant.gravity_field().gravity_vector()
        robodyn.initialize(root_context, q, base, g_B)

    def apply_grasps(self, root_context) -> None:
        """The grasp latch's decisions (`GraspLatch`) onto the plant's welds and capture
        pulls: call between simulator steps, every RoboDyn period (the harness does)."""
        latch = self.side.latch
        if latch is None:
            return
        targets = list(self.side.world.grasp_targets)
        decisions = latch.decisions(latch.GetMyContextFromRoot(root_context))
        plant = self.plant
        plant_context = plant.GetMyMutableContextFromRoot(root_context)
        for gripper, (held, pulled, closure) in zip(latch.grippers, decisions, strict=True):
            self.side.welds.apply(plant, plant_context, gripper,
                                  targets[int(held)] if held >= 0 else None,
                                  targets[int(pulled)] if pulled >= 0 else None, closure)

    def _target_index(self, target: str) -> int:
        return list(self.side.world.grasp_targets).index(target)

    def _check_inputs_connected(self, root_context) -> None:
        if self.robodyn is not None:
            return
        context = self.diagram.GetMyContextFromRoot(root_context)
        open_inputs = [name for name in self.input_columns
                       if not self.diagram.GetInputPort(name).HasValue(context)]
        if open_inputs:
            raise ValueError(f"station inputs {open_inputs} are not connected: a station with "
                             "drive_commands: external takes the drives' 50 Hz packet from "
                             f"its inputs {list(self.input_columns)}; connect each one")

    def simulator(self, diagram: Diagram, robodyn: RoboDyn | None = None) -> Simulator:
        """A Simulator of `diagram` (which holds this station) at the station's start:
        posture and grasp set, initialized, the torque filter started; `robodyn`: a RoboDyn
        wired outside the station (`connect_robodyn`), started at the posture too."""
        context = diagram.CreateDefaultContext()
        self.initialize(context)
        if robodyn is not None and robodyn is not self.robodyn:
            self.initialize_robodyn(robodyn, context)
        simulator = Simulator(diagram, context)
        ApplySimulatorConfig(self.config.simulator, simulator)
        simulator.Initialize()
        self.start_torques(context)
        return simulator

    def holding_torques(self, root_context) -> np.ndarray:
        """Generalized forces (nv) that hold the plant still where it is (`rest.py`)."""
        plant = self.plant
        plant_context = plant.GetMyContextFromRoot(root_context)
        welded = [plant.GetFrameByName(gripper, self.side.r2) for gripper, target in
                  self.side.welds.held(plant, plant_context).items() if target]
        return holding_torques(plant, plant_context, self.side.offload, welded)

    def start_torques(self, root_context) -> None:
        """Call after `Simulator.Initialize()` (which sets the blended gravity scale): the
        drives' packet holds take the packet as it is at the start; a robot switched on
        holding its posture already commands its compensation torques, so the
        impedance loop's torque filter, and the torque loop's previous command, start at the
        feedforward and gravity torques the drives' packet carries (RoboDyn's, or an
        external controller's) rather than at 0; every drive already carries the current that
        holds the load (the springs are deflected by `initialize`): the winding, the current
        loop's estimate, the velocity loop's integrator and, at 500 Hz, the held bridge
        voltage."""
        self.packet.latch(root_context)
        torque = (self.packet.value("feedforward_torque", root_context)
                  + self.packet.value("gravity_torque", root_context))
        loops = self.chain("series_elastic").loops
        for loop in (loops.impedance, loops.torque):
            loop.set_initial_torque(loop.GetMyMutableContextFromRoot(root_context), torque)
        holding = self.holding_torques(root_context)
        currents = {}
        for chain in self.chains:
            drives, loops = chain.actuators, chain.loops
            current = motor_torques(self.plant, chain.joint_names, holding) / (
                drives.gear_ratio * drives.torque_constant)
            for loop in (loops.current, loops.velocity):
                loop.set_initial_current(loop.GetMyMutableContextFromRoot(root_context), current)
            if loops.latch is not None:  # the held bridge voltage that keeps that current
                loops.latch.set_held(loops.latch.GetMyMutableContextFromRoot(root_context),
                                           drives.resistance * current)
            currents.update(zip(chain.joint_names, current, strict=True))
        electrics = self.side.electrics
        electrics.set_initial_current(
            electrics.GetMyMutableContextFromRoot(root_context),
            [currents[name] for name in self.columns("truth_motor_current")])


def _place_on_target(station: Station, plant_context, gripper: str, target: str) -> None:
    """Move the floating robot so that `gripper` sits on the target's grasp frame."""
    plant, r2 = station.plant, station.side.r2
    instance = plant.GetModelInstanceByName(station.side.world.grasp_targets[target])
    X_WG = plant.GetFrameByName("grasp", instance).CalcPoseInWorld(plant_context)
    root = plant.GetBodyByName("r2/robot_world", r2)
    X_TR = root.body_frame().CalcPose(plant_context, plant.GetFrameByName(gripper, r2))
    plant.SetFreeBodyPose(plant_context, root, X_WG @ X_TR)


def add_station(builder: DiagramBuilder, config: StationConfig) -> Station:
    """The station Diagram, named `config.name`, added to `builder`."""
    config.check()
    # The plant's drives and the controllers' model of them (RoboDyn's rigid models, the
    # Multi-Loop's figures, the drives' sensor calibration) differ by plant.actuation_overlay.
    truth, model = overlaid(load_actuation(), robot=config.robot.actuation_overlay,
                            plant=config.plant.actuation_overlay)
    gains = load_multiloop_gains(DIAGRAMS_DIR / config.multiloop_gains)
    gains.check_command_period(config.robodyn_period, config.multiloop_gains)
    inner = DiagramBuilder()
    side = add_plant_side(inner, config, truth)
    models = build_models(config, model)
    elastic = models.series_elastic_joint_names()
    chains, bridge_voltage, bridge_open = add_joint_control(
        inner, side, config, model, gains, elastic)
    packet = add_drive_packet(inner, chains, models.joint_names(), elastic, config)
    columns, sensing = export_sensing(inner, side, chains, bridge_voltage, bridge_open, config,
                                      elastic)
    robodyn, input_columns = None, {}
    if config.drive_commands == "robodyn":
        robodyn = add_robodyn(inner, config, models, columns["joint_fault"])
        connect_robodyn(inner, robodyn, sensing, packet.inputs)
        for name in ROBODYN_COMMANDS:
            inner.ExportInput(robodyn.diagram.GetInputPort(name), name)
        sets = {"joints": models.joint_names(), "elastic": elastic}
        for spec in port_specs("output", "robodyn"):
            if spec.mode == "robodyn":
                inner.ExportOutput(robodyn.diagram.GetOutputPort(spec.name), spec.name)
                if spec.columns:
                    columns[spec.name] = tuple(sets[spec.columns])
    else:
        for name, port in packet.inputs.items():
            inner.ExportInput(port, name)
        input_columns = dict(packet.columns)
    diagram = builder.AddNamedSystem(config.name, inner.Build())
    return Station(config, diagram, side, tuple(chains), packet, robodyn, columns,
                   input_columns)


def build_station(config: StationConfig) -> tuple[Diagram, Station]:
    """The station alone, as the root diagram (a Simulator runs it as it is)."""
    builder = DiagramBuilder()
    station = add_station(builder, config)
    diagram = builder.Build()
    diagram.set_name(f"{config.name}_root")
    return diagram, station
