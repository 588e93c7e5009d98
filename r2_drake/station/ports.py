"""The station's exported ports: what a supervisor, logger or benchmark connects to.

The station is one Drake `Diagram` (like `MakeHardwareStation` in Drake's hardware_sim); its
systems stay inside it and only these ports leave it. Each vector port has named columns
(`Station.columns(name)`); rates are the producing system's.

Inputs (abstract, optional):

    monitor_command       list of MonitorCommand: goals, plans, resumes (50 Hz; `Supervisor`
                          uses the monitor's Python API instead)

Outputs (port, columns, unit, rate: what):

    position_measured     elastic    rad        5 kHz   link angles as the drives sense them
    velocity_measured     elastic    rad/s      5 kHz   link velocities as sensed
    torque_measured       elastic    N m        5 kHz   spring torque, k x deflection
    position_command      joints     rad        50 Hz   Trajectory Manager's breadcrumbs
    velocity_command      joints     rad/s      50 Hz
    acceleration_command  joints     rad/s^2    50 Hz
    stiffness             elastic    N m/rad    50 Hz   Desired Dynamics
    damping               elastic    N m s/rad  50 Hz   Desired Dynamics
    torque_limit          elastic    N m        50 Hz   blended feedback torque limit
    feedforward_torque    elastic    N m        50 Hz   Inverse Dynamics M(q) a
    gravity_torque        elastic    N m        50 Hz   Inverse Dynamics gravity, scaled
    deviation_ratio       elastic    1          50 Hz   monitor's |e| k scale / limit
    contact_residual      elastic    N m        50 Hz   spring torque the model cannot explain
    monitor_status        abstract              50 Hz   MonitorStatus: goals, queue, events
    feedback_torque       elastic    N m        5 kHz   impedance feedback, after its limit
    torque_desired        elastic    N m        5 kHz   impedance loop torque command
    command_stale         elastic    flag       5 kHz   1: the joint's breadcrumbs are too old
                                                        (held, the watchdog)
    joint_fault           driven     code       5 kHz   latched drive fault (0: none; codes
                                                        in r2_drake.multiloop.current_loop)
    bridge_voltage        actuators  V          5 kHz   every bridge's voltage command
    bridge_open           actuators  flag       5 kHz   1: the drive opened its bridge
    motor_current         actuators  A          5 kHz   true winding currents
    load_cell_wrench      cells x 6  N m, N     5 kHz   six-axis load cells [t; f] (if any)
    plant_state           plant                 5 kHz   the MultibodyPlant's state
    body_poses            abstract              5 kHz   every body's pose in the world
    contact_results       abstract              5 kHz   the plant's ContactResults
    query_object          abstract                      SceneGraph's (for visualizers)
    obstacle_contact_force  fx fy fz norm  N    5 kHz   contact force on the person's
                                                        forearm (only with an obstacle)
    tap_force             fx fy fz   N          5 kHz   the person's tap on R2 (same)

Column sets: `elastic` the series-elastic joints (RoboDyn's monitored joints), `joints` all of
RoboDyn's joints, `driven` every drive in chain order, `actuators` the plant's actuator order.
"""

from pydrake.systems.primitives import MatrixGain, Multiplexer

from r2_drake.plant.contact_force_sensor import ContactForceSensor
from r2_drake.plant.drive_index import actuator_names
from r2_drake.plant.fault_injector import FaultInjector
from r2_drake.plant.load_cell import LOAD_CELLS, LoadCell

WRENCH_AXES = ("tx", "ty", "tz", "fx", "fy", "fz")


def export_ports(builder, side, chains, brainstem, bridge_voltage,
                 bridge_open, config) -> dict[str, tuple]:
    """Exports every port of the table from the station's inner `builder` (the load cells
    through `config.faults`' load_cell faults); returns the columns of each vector port by
    name."""
    plant, monitor = side.plant, brainstem.monitor
    manager, inverse_dynamics = brainstem.manager, brainstem.inverse_dynamics
    elastic = tuple(brainstem.models.series_elastic_joint_names())
    joints = tuple(manager.joint_names())
    actuators = tuple(actuator_names(plant))
    driven = tuple(name for chain in chains for name in chain.joint_names)
    builder.ExportInput(monitor.get_command_input_port(), "monitor_command")
    columns = {}

    def export(name, port, names=None):
        builder.ExportOutput(port, name)
        if names is not None:
            columns[name] = tuple(names)

    multiloop = next(chain for chain in chains if chain.series_elastic)
    linear, impedance = multiloop.sensors.linear, multiloop.loops.impedance
    export("position_measured", linear.position_measured, elastic)
    export("velocity_measured", linear.velocity_measured, elastic)
    export("torque_measured", linear.torque_measured, elastic)
    export("position_command", manager.get_position_command_output_port(), joints)
    export("velocity_command", manager.get_velocity_command_output_port(), joints)
    export("acceleration_command", manager.get_acceleration_command_output_port(), joints)
    export("stiffness", brainstem.desired_dynamics.get_stiffness_output_port(), elastic)
    export("damping", brainstem.desired_dynamics.get_damping_output_port(), elastic)
    export("torque_limit", brainstem.torque_limits.get_torque_limit_output_port(), elastic)
    export("feedforward_torque", inverse_dynamics.get_feedforward_torque_output_port(),
           elastic)
    export("gravity_torque", inverse_dynamics.get_gravity_torque_output_port(), elastic)
    export("deviation_ratio", monitor.get_deviation_ratio_output_port(), elastic)
    export("contact_residual", brainstem.contact_residual.get_residual_output_port(), elastic)
    export("monitor_status", monitor.get_monitor_status_output_port())
    export("feedback_torque", impedance.get_feedback_torque_output_port(), elastic)
    # Picked from the loop's bundle in C++: a Python port would cost a crossing per tick.
    torque_desired = builder.AddNamedSystem(
        "torque_desired", MatrixGain(impedance.layout.selector("torque_desired")))
    builder.Connect(impedance.get_bundle_output_port(), torque_desired.get_input_port())
    export("torque_desired", torque_desired.get_output_port(), elastic)
    export("command_stale", impedance.get_command_stale_output_port(), elastic)
    faults = builder.AddNamedSystem(
        "joint_faults", Multiplexer([len(chain.joint_names) for chain in chains]))
    for i, chain in enumerate(chains):
        builder.Connect(chain.loops.current.get_joint_fault_output_port(),
                        faults.get_input_port(i))
    export("joint_fault", faults.get_output_port(0), driven)
    export("bridge_voltage", bridge_voltage, actuators)
    export("bridge_open", bridge_open, actuators)
    export("motor_current", side.electrics.get_motor_current_output_port(), actuators)
    cells = [cell for cell in LOAD_CELLS if plant.HasFrameNamed(cell, side.r2)]
    if cells:
        load_cell = builder.AddNamedSystem("load_cells", LoadCell(plant, cells, side.r2))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        load_cell.get_reaction_forces_input_port())
        export("load_cell_wrench",
               _with_cell_faults(builder, load_cell.get_wrench_output_port(), cells, config),
               [f"{cell}/{axis}" for cell in cells for axis in WRENCH_AXES])
    export("plant_state", plant.get_state_output_port(), plant.GetStateNames())
    export("body_poses", plant.get_body_poses_output_port())
    export("contact_results", plant.get_contact_results_output_port())
    export("query_object", side.scene_graph.get_query_output_port())
    if side.obstacle is not None:
        sensor = builder.AddNamedSystem("obstacle_contact_force", ContactForceSensor(
            plant, side.obstacle.model.body, side.r2))
        builder.Connect(plant.get_contact_results_output_port(),
                        sensor.get_contact_results_input_port())
        export("obstacle_contact_force", sensor.get_contact_force_output_port(),
               ("fx", "fy", "fz", "norm"))
        export("tap_force", side.obstacle.tap.get_force_output_port(), ("fx", "fy", "fz"))
    return columns


def _with_cell_faults(builder, wrench, cells, config):
    """The load cells' `wrench` as its readers see it: through a FaultInjector on the six
    channels of each cell that a load_cell fault names, else as it is."""
    for i, fault in enumerate(config.faults):
        if fault.signal == "load_cell" and fault.joint not in cells:
            raise ValueError(f"faults[{i}].joint = {fault.joint!r}: the {config.robot.variant} "
                             f"robot has no such load cell; allowed: {cells}")
    axes = len(WRENCH_AXES)

    def rule(fault):
        if fault.signal != "load_cell" or fault.joint not in cells:
            return []
        return [axes * cells.index(fault.joint) + k for k in range(axes)]

    if not (config.fault_injection or any(rule(fault) for fault in config.faults)):
        return wrench
    injector = builder.AddNamedSystem("load_cells/faults", FaultInjector(
        axes * len(cells), rule, cells, config.faults,
        period=config.plant.multibody.time_step, seed=config.plant.sensors.seed))
    builder.Connect(wrench, injector.get_healthy_input_port())
    return injector.get_faulted_output_port()
