"""RoboDyn on the brainstem as one Diagram (paper Fig. 4), and its wiring to a station.

TrajectoryMonitor -> TrajectoryManager -> (q, v, a commands) -> InverseDynamics ->
DesiredDynamics; TorqueLimits and GravityScale blend the supervisor's targets
(DynamicsCommands). ContactResidual compares the series-elastic torque sensors with the model's
expected torque and feeds the monitor's residual detector.

The Diagram's ports (`ROBODYN_INPUTS`, `ROBODYN_OUTPUTS`) carry the station's names:
`connect_robodyn` wires its sensing inputs to a station's sensing outputs and its packet
outputs to the drives' packet (`drive_packet.PACKET`). The default station holds RoboDyn and
connects it there with this same function; a station built with `drive_commands: external`
holds none, and a caller may connect a RoboDyn (or any controller of its own) outside it.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from r2_drake.layout import selection_matrix
from r2_drake.model.actuation import ActuationConfig
from r2_drake.robodyn.dynamics.contact_residual import ContactResidual
from r2_drake.robodyn.dynamics.desired_dynamics import DesiredDynamics
from r2_drake.robodyn.dynamics.dynamics_commands import DynamicsCommands
from r2_drake.robodyn.dynamics.gravity_scale import GravityScale, limb_of_joint
from r2_drake.robodyn.dynamics.inverse_dynamics import InverseDynamics
from r2_drake.robodyn.dynamics.torque_limits import TorqueLimits
from r2_drake.robodyn.kinematics.manager import TrajectoryManager
from r2_drake.robodyn.kinematics.monitor import TrajectoryMonitor
from r2_drake.robodyn.rigid_models import R2_BASES, RigidModels, build_r2_rigid_models
from r2_drake.station.config import StationConfig
from r2_drake.station.drive_packet import PACKET

# The commands come from a supervisor; the sensing from the station's drives.
ROBODYN_COMMANDS = ("monitor_command", "dynamics_command")
ROBODYN_SENSING = ("position_measured", "velocity_measured", "torque_measured", "joint_fault")
ROBODYN_INPUTS = ROBODYN_COMMANDS + ROBODYN_SENSING
ROBODYN_OUTPUTS = (*PACKET, "acceleration_command", "deviation_ratio", "contact_residual",
                   "monitor_status")


@dataclasses.dataclass(frozen=True)
class RoboDyn:
    """The RoboDyn Diagram and its blocks (for the station package's start sequence and the
    supervisor's planning model)."""

    diagram: Diagram
    models: RigidModels
    commands: DynamicsCommands
    monitor: TrajectoryMonitor
    manager: TrajectoryManager
    inverse_dynamics: InverseDynamics
    desired_dynamics: DesiredDynamics
    torque_limits: TorqueLimits
    gravity_scale: GravityScale
    contact_residual: ContactResidual

    def initialize(self, root_context, positions: np.ndarray, base: str, gravity_in_base):
        """At t = 0: the commands at `positions` (RoboDyn's joint order), Inverse Dynamics
        rooted at `base` with gravity `gravity_in_base` (expressed in the base frame)."""
        manager, inverse_dynamics = self.manager, self.inverse_dynamics
        manager.set_initial_positions(manager.GetMyMutableContextFromRoot(root_context),
                                      positions)
        inverse_dynamics.set_base(inverse_dynamics.GetMyMutableContextFromRoot(root_context),
                                  base, gravity_in_base)


def build_models(config: StationConfig, actuation: ActuationConfig) -> RigidModels:
    bases = [b for b in R2_BASES if b != config.robot.base_frame]
    return build_r2_rigid_models(config.robot.variant, [config.robot.base_frame, *bases],
                                 actuation)


def add_robodyn(builder, config: StationConfig, models: RigidModels,
                driven_joint_names) -> RoboDyn:
    """RoboDyn as one subsystem `robodyn` of `builder`; its `joint_fault` input takes every
    drive's fault code in `driven_joint_names`' order (the station's `joint_fault`)."""
    inner = DiagramBuilder()
    elastic = list(models.series_elastic_joint_names())
    n_se = len(elastic)
    base = config.robot.base_frame
    add = inner.AddNamedSystem
    commands = add("dynamics_commands", DynamicsCommands(
        elastic, models.bases(), config.dynamics_targets, initial_base=base,
        period=config.robodyn_period))
    manager = add("trajectory_manager",
                  TrajectoryManager(models, config.robodyn("trajectory_manager")))
    monitor = add("trajectory_monitor", TrajectoryMonitor(
        manager.command_spec(),
        dataclasses.replace(config.robodyn("trajectory_monitor"), monitored_joints=elastic)))
    inverse_dynamics = add("inverse_dynamics", InverseDynamics(
        models, dataclasses.replace(config.robodyn("inverse_dynamics"), initial_base=base)))
    desired_dynamics = add("desired_dynamics",
                           DesiredDynamics(n_se, config.robodyn("desired_dynamics")))
    torque_limits = add("torque_limits", TorqueLimits(n_se, config.robodyn("torque_limits")))
    gravity_scale = add("gravity_scale", GravityScale(
        [limb_of_joint(n) for n in elastic], config.robodyn("gravity_scale")))
    if gravity_scale.limbs() != commands.limbs():
        raise ValueError(f"limb order {gravity_scale.limbs()} != {commands.limbs()}")
    residual = add("contact_residual", ContactResidual(n_se, config.robodyn_period))
    blocks = RoboDyn(None, models, commands, monitor, manager, inverse_dynamics,
                     desired_dynamics, torque_limits, gravity_scale, residual)
    elastic_faults = _wire(inner, blocks, driven_joint_names)
    _export(inner, blocks, elastic_faults)
    diagram = builder.AddNamedSystem("robodyn", inner.Build())
    return dataclasses.replace(blocks, diagram=diagram)


def connect_robodyn(builder, robodyn: RoboDyn, sensing_outputs, packet_inputs) -> None:
    """RoboDyn's sensing inputs from `sensing_outputs` (name -> OutputPort) and its packet
    outputs into `packet_inputs` (name -> InputPort), both named as in the station's table."""
    for name in ROBODYN_SENSING:
        builder.Connect(sensing_outputs[name], robodyn.diagram.GetInputPort(name))
    for name in PACKET:
        if name in packet_inputs:
            builder.Connect(robodyn.diagram.GetOutputPort(name), packet_inputs[name])


def _connect_residual(builder, residual: ContactResidual, inverse_dynamics, manager,
                      elastic: list[str]) -> None:
    """The torque residual's model inputs (its order is the monitor's, `elastic`)."""
    select = builder.AddNamedSystem("contact_residual/acceleration_command", MatrixGain(
        selection_matrix(elastic, list(manager.joint_names()))))
    connect = builder.Connect
    connect(manager.get_acceleration_command_output_port(), select.get_input_port())
    connect(select.get_output_port(), residual.get_acceleration_command_input_port())
    connect(inverse_dynamics.get_feedforward_torque_output_port(),
            residual.get_feedforward_torque_input_port())
    connect(inverse_dynamics.get_gravity_torque_output_port(),
            residual.get_gravity_torque_input_port())
    connect(inverse_dynamics.get_mass_matrix_output_port(),
            residual.get_mass_matrix_input_port())


def _wire(inner, blocks: RoboDyn, driven_joint_names):
    """RoboDyn's blocks to one another (paper Fig. 4); returns the selection of the
    series-elastic drives' fault codes (the `joint_fault` input's system)."""
    commands, monitor, manager = blocks.commands, blocks.monitor, blocks.manager
    inverse_dynamics, desired_dynamics = blocks.inverse_dynamics, blocks.desired_dynamics
    torque_limits, gravity_scale = blocks.torque_limits, blocks.gravity_scale
    residual, elastic = blocks.contact_residual, list(blocks.models.series_elastic_joint_names())
    add = inner.AddNamedSystem
    connect = inner.Connect
    connect(monitor.get_trajectory_request_output_port(),
            manager.get_trajectory_request_input_port())
    connect(manager.get_trajectory_progress_output_port(),
            monitor.get_trajectory_progress_input_port())
    connect(manager.get_position_command_output_port(),
            monitor.get_position_command_input_port())
    connect(desired_dynamics.get_stiffness_output_port(), monitor.get_stiffness_input_port())
    connect(torque_limits.get_torque_limit_output_port(), monitor.get_torque_limit_input_port())
    connect(manager.get_desired_state_output_port(),
            inverse_dynamics.get_desired_state_input_port())
    connect(manager.get_acceleration_command_output_port(),
            inverse_dynamics.get_desired_acceleration_input_port())
    connect(gravity_scale.get_gravity_scale_output_port(),
            inverse_dynamics.get_gravity_scale_input_port())
    connect(commands.get_output_port_named("base"), inverse_dynamics.get_base_input_port())
    connect(commands.get_output_port_named("desired_contact_wrench"),
            inverse_dynamics.get_contact_wrench_input_port())
    connect(inverse_dynamics.get_effective_inertia_output_port(),
            desired_dynamics.get_effective_inertia_input_port())
    connect(commands.get_output_port_named("desired_natural_frequency"),
            desired_dynamics.get_desired_natural_frequency_input_port())
    connect(commands.get_output_port_named("desired_damping_ratio"),
            desired_dynamics.get_desired_damping_ratio_input_port())
    connect(commands.get_output_port_named("desired_torque_limit"),
            torque_limits.get_desired_torque_limit_input_port())
    connect(commands.get_output_port_named("desired_gravity_scale"),
            gravity_scale.get_desired_gravity_scale_input_port())
    _connect_residual(inner, residual, inverse_dynamics, manager, elastic)
    connect(residual.get_residual_output_port(), monitor.get_contact_residual_input_port())
    elastic_faults = add("joint_fault/series_elastic", MatrixGain(
        selection_matrix(elastic, list(driven_joint_names))))
    connect(elastic_faults.get_output_port(), monitor.get_joint_fault_input_port())

    return elastic_faults


def _export(inner, blocks: RoboDyn, elastic_faults) -> None:
    """RoboDyn's ports, named as in the station's table (ROBODYN_INPUTS, ROBODYN_OUTPUTS)."""
    monitor, manager, residual = blocks.monitor, blocks.manager, blocks.contact_residual
    desired_dynamics, inverse_dynamics = blocks.desired_dynamics, blocks.inverse_dynamics
    torque_limits = blocks.torque_limits
    inner.ExportInput(monitor.get_command_input_port(), "monitor_command")
    inner.ExportInput(blocks.commands.get_command_input_port(), "dynamics_command")
    inner.ExportInput(monitor.get_position_measured_input_port(), "position_measured")
    inner.ExportInput(residual.get_velocity_measured_input_port(), "velocity_measured")
    inner.ExportInput(residual.get_torque_measured_input_port(), "torque_measured")
    inner.ExportInput(elastic_faults.get_input_port(), "joint_fault")
    for name, port in (
            ("position_command", manager.get_position_command_output_port()),
            ("velocity_command", manager.get_velocity_command_output_port()),
            ("stiffness", desired_dynamics.get_stiffness_output_port()),
            ("damping", desired_dynamics.get_damping_output_port()),
            ("torque_limit", torque_limits.get_torque_limit_output_port()),
            ("feedforward_torque", inverse_dynamics.get_feedforward_torque_output_port()),
            ("gravity_torque", inverse_dynamics.get_gravity_torque_output_port()),
            ("acceleration_command", manager.get_acceleration_command_output_port()),
            ("deviation_ratio", monitor.get_deviation_ratio_output_port()),
            ("contact_residual", residual.get_residual_output_port()),
            ("monitor_status", monitor.get_monitor_status_output_port())):
        inner.ExportOutput(port, name)
