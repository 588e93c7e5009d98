"""RoboDyn on the brainstem, wired to the joint controllers (paper Fig. 4).

TrajectoryMonitor -> TrajectoryManager -> (q, v, a commands) -> InverseDynamics ->
DesiredDynamics; TorqueLimits and GravityScale blend the supervisor's targets
(DynamicsCommands). ContactResidual compares the series-elastic torque sensors with the model's
expected torque and feeds the monitor's residual detector. Every series-elastic
ImpedanceLoop receives its breadcrumbs, stiffness, damping, torque limit, feedforward and
gravity torques; every position loop its breadcrumbs.
"""

import dataclasses

import numpy as np
from pydrake.systems.primitives import MatrixGain, Multiplexer

from r2_drake import layout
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
from r2_drake.station.joint_control import Chain, with_faults


@dataclasses.dataclass(frozen=True)
class Brainstem:
    models: RigidModels
    commands: DynamicsCommands
    monitor: TrajectoryMonitor
    manager: TrajectoryManager
    inverse_dynamics: InverseDynamics
    desired_dynamics: DesiredDynamics
    torque_limits: TorqueLimits
    gravity_scale: GravityScale
    contact_residual: ContactResidual


def build_models(config: StationConfig, actuation: ActuationConfig) -> RigidModels:
    bases = [b for b in R2_BASES if b != config.robot.base_frame]
    return build_r2_rigid_models(config.robot.variant, [config.robot.base_frame, *bases],
                                 actuation)


def add_brainstem(builder, config: StationConfig, models: RigidModels,
                  chains: list[Chain]) -> Brainstem:
    elastic = list(models.series_elastic_joint_names())
    n_se = len(elastic)
    base = config.robot.base_frame
    add = builder.AddNamedSystem
    commands = add("dynamics_commands", DynamicsCommands(
        elastic, models.bases(), config.dynamics_targets, initial_base=base))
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
    connect = builder.Connect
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
    joints = list(manager.joint_names())
    for chain in chains:
        S = selection_matrix(list(chain.joint_names), joints)
        select = add(f"{chain.name}/breadcrumbs", MatrixGain(np.kron(np.eye(2), S)))
        connect(manager.get_desired_state_output_port(), select.get_input_port())
        connect(with_faults(builder, chain.name, "desired_state", select.get_output_port(),
                            layout.desired_state(len(chain.joint_names)), chain.joint_names,
                            config), chain.desired_state_input)
        if not chain.series_elastic:
            continue
        if list(chain.joint_names) != elastic:
            raise ValueError(f"series-elastic chain order {chain.joint_names} != {elastic}")
        connect(chain.sensors.linear.position_measured,
                monitor.get_position_measured_input_port())
        residual = _add_contact_residual(builder, chain, inverse_dynamics, manager, monitor,
                                         config.robodyn_period)
        connect(chain.loops.current.get_joint_fault_output_port(),
                monitor.get_joint_fault_input_port())
        # RoboDyn's 50 Hz signals gathered in C++: one input of the 5 kHz ImpedanceLoop.
        dynamics = add(f"{chain.name}/dynamics", Multiplexer([n_se] * 5))
        for i, port in enumerate((desired_dynamics.get_stiffness_output_port(),
                                  desired_dynamics.get_damping_output_port(),
                                  torque_limits.get_torque_limit_output_port(),
                                  inverse_dynamics.get_feedforward_torque_output_port(),
                                  inverse_dynamics.get_gravity_torque_output_port())):
            connect(port, dynamics.get_input_port(i))
        connect(with_faults(builder, chain.name, "dynamics", dynamics.get_output_port(0),
                            layout.dynamics(n_se), chain.joint_names, config),
                chain.loops.impedance.get_dynamics_input_port())
    return Brainstem(models, commands, monitor, manager, inverse_dynamics, desired_dynamics,
                     torque_limits, gravity_scale, residual)


def _add_contact_residual(builder, chain: Chain, inverse_dynamics, manager, monitor,
                          period: float) -> ContactResidual:
    """The torque residual of the series-elastic `chain` (its order is the monitor's)."""
    names = list(chain.joint_names)
    residual = builder.AddNamedSystem("contact_residual", ContactResidual(len(names), period))
    select = builder.AddNamedSystem("contact_residual/acceleration_command", MatrixGain(
        selection_matrix(names, list(manager.joint_names()))))
    connect = builder.Connect
    connect(manager.get_acceleration_command_output_port(), select.get_input_port())
    connect(select.get_output_port(), residual.get_acceleration_command_input_port())
    connect(chain.sensors.linear.torque_measured, residual.get_torque_measured_input_port())
    connect(chain.sensors.linear.velocity_measured, residual.get_velocity_measured_input_port())
    connect(inverse_dynamics.get_feedforward_torque_output_port(),
            residual.get_feedforward_torque_input_port())
    connect(inverse_dynamics.get_gravity_torque_output_port(),
            residual.get_gravity_torque_input_port())
    connect(inverse_dynamics.get_mass_matrix_output_port(),
            residual.get_mass_matrix_input_port())
    connect(residual.get_residual_output_port(), monitor.get_contact_residual_input_port())
    return residual
