"""Builds the whole R2 station from a StationConfig: plant side, Multi-Loop, RoboDyn.

The station is one Diagram with exported, named ports (the table in
`r2_drake.station.ports`). `add_station` adds it to a caller's DiagramBuilder (a simulation
connects its visualizer and loggers to the ports before building); `build_station` returns
it on its own. `Station.initialize` sets the start: posture, grasp, the springs deflected by
the posture's load (`rest.py`), and the commands equal to the posture; `Station.simulator`
does the whole start sequence. A supervisor commands it through
`r2_drake.station.supervisor.Supervisor`.
"""

import dataclasses

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort

from r2_drake.model.actuation import load_actuation
from r2_drake.model.actuation_overlay import overlaid
from r2_drake.model.posture import link_angles, set_link_angles
from r2_drake.multiloop.config import load_multiloop_gains
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.station.brainstem import Brainstem, add_brainstem, build_models
from r2_drake.station.config import StationConfig
from r2_drake.station.joint_control import Chain, add_joint_control
from r2_drake.station.plant_side import PlantSide, add_plant_side
from r2_drake.station.ports import export_ports
from r2_drake.station.rest import holding_torques, motor_torques, preload_springs


@dataclasses.dataclass(frozen=True)
class Station:
    """The station subsystem of a caller's diagram and its start sequence. Callers connect to
    its ports (`port`, `columns`) and command it through `Supervisor`; `side`, `chains` and
    `brainstem` are its insides, for the station package."""

    config: StationConfig
    diagram: Diagram
    side: PlantSide
    chains: tuple[Chain, ...]
    brainstem: Brainstem
    port_columns: dict[str, tuple[str, ...]]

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

    def columns(self, name: str) -> tuple[str, ...]:
        """The names of the vector port `name`'s entries."""
        return self.port_columns[name]

    def chain(self, name: str) -> Chain:
        return next(c for c in self.chains if c.name == name)

    def initialize(self, root_context, posture: dict[str, float] | None = None) -> None:
        """Posture (the config's unless given) and grasp at t = 0, at rest: the springs
        deflected by the load; commands start at the measured posture."""
        robot = self.config.robot
        plant, welds = self.plant, self.side.welds
        plant_context = plant.GetMyMutableContextFromRoot(root_context)
        posture = dict(robot.initial_posture) if posture is None else posture
        set_link_angles(plant, plant_context, posture, self.side.r2)
        welds.release_all(plant, plant_context)
        if robot.floating and robot.initial_grasp:
            _place_on_target(self, plant_context, robot.base_frame, robot.initial_grasp)
            welds.set_grasp(plant, plant_context, robot.base_frame, robot.initial_grasp)
        preload_springs(plant, plant_context, self.holding_torques(root_context))
        brainstem = self.brainstem
        angles = link_angles(plant, plant_context, self.side.r2)
        q = np.array([angles[name] for name in brainstem.manager.joint_names()])
        brainstem.manager.set_initial_positions(
            brainstem.manager.GetMyMutableContextFromRoot(root_context), q)
        X_WB = plant.GetFrameByName(robot.base_frame, self.side.r2).CalcPoseInWorld(
            plant_context)
        g_B = X_WB.rotation().inverse() @ plant.gravity_field().gravity_vector()
        inverse_dynamics = brainstem.inverse_dynamics
        id_context = inverse_dynamics.GetMyMutableContextFromRoot(root_context)
        inverse_dynamics.set_base(id_context, robot.base_frame, g_B)

    def simulator(self, diagram: Diagram) -> Simulator:
        """A Simulator of `diagram` (which holds this station) at the station's start:
        posture and grasp set, initialized, the torque filter started."""
        context = diagram.CreateDefaultContext()
        self.initialize(context)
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
        """Call after `Simulator.Initialize()` (which sets the blended gravity scale): a robot
        switched on holding its posture already commands its compensation torques, so the
        impedance loop's torque filter, and the torque loop's previous command, start there
        rather than at 0; every drive already carries the current that holds the load (the
        springs are deflected by `initialize`): the winding, the current loop's estimate, the
        velocity loop's integrator and, at 500 Hz, the held bridge voltage."""
        inverse_dynamics = self.brainstem.inverse_dynamics
        id_context = inverse_dynamics.GetMyContextFromRoot(root_context)
        loops = self.chain("multiloop").loops
        torque = (inverse_dynamics.get_feedforward_torque_output_port().Eval(id_context)
                  + inverse_dynamics.get_gravity_torque_output_port().Eval(id_context))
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
        electrics.set_initial_current(electrics.GetMyMutableContextFromRoot(root_context),
                                      [currents[name] for name in self.columns("motor_current")])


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
    chains, bridge_voltage, bridge_open = add_joint_control(
        inner, side, config, model, gains, models.series_elastic_joint_names())
    brainstem = add_brainstem(inner, config, models, chains)
    columns = export_ports(inner, side, chains, brainstem, bridge_voltage, bridge_open, config)
    diagram = builder.AddNamedSystem(config.name, inner.Build())
    return Station(config, diagram, side, tuple(chains), brainstem, columns)


def build_station(config: StationConfig) -> tuple[Diagram, Station]:
    """The station alone, as the root diagram (a Simulator runs it as it is)."""
    builder = DiagramBuilder()
    station = add_station(builder, config)
    diagram = builder.Build()
    diagram.set_name(f"{config.name}_root")
    return diagram, station
