"""The station's exported ports: what a supervisor, controller, logger or benchmark connects to.

The station is one Drake `Diagram` (like `MakeHardwareStation` in Drake's hardware_sim); its
systems stay inside it and only these ports leave it. `PORTS` is the one table of them (the
README's and docs/architecture.md's tables are generated from it: `markdown_table`). Each
vector port has named columns (`Station.columns(name)`); rates are the producing system's.
Ports whose name starts with `truth_` are the simulator's ground truth: for loggers, metrics
and tests, never for control (a real R2 has no such signal).

Column sets: `elastic` the series-elastic joints (RoboDyn's monitored joints), `joints` all of
RoboDyn's joints, `driven` every drive in chain order, `actuators` the plant's actuator order,
`cells` the variant's six-axis load cells (`cell/tx` ... `cell/fz`), `plant` the plant's
state names.
"""

import dataclasses

from pydrake.systems.primitives import MatrixGain, Multiplexer

from r2_drake.errors import ConfigError
from r2_drake.model.pen import PEN_BODY, PEN_MODEL
from r2_drake.plant.contact_force_sensor import ContactForceSensor
from r2_drake.plant.drive_index import actuator_names
from r2_drake.plant.fault_injector import FaultInjector
from r2_drake.plant.load_cell import LOAD_CELLS, LoadCell

WRENCH_AXES = ("tx", "ty", "tz", "fx", "fy", "fz")


@dataclasses.dataclass(frozen=True)
class PortSpec:
    name: str
    direction: str  # "input" | "output"
    columns: str  # a column set (module docstring), fixed names, or "" (abstract)
    unit: str
    rate: str
    what: str
    mode: str = "both"  # "robodyn": with RoboDyn inside; "external": drive_commands external
    when: str = ""  # "": always; else the condition (e.g. "with an obstacle")


_PACKET_INPUT = "external"  # the drives' packet: inputs when the station holds no RoboDyn

PORTS = (
    PortSpec("monitor_command", "input", "", "", "50 Hz",
             "`MonitorCommand`s: goals, plans, resumes (abstract, optional)", "robodyn"),
    PortSpec("dynamics_command", "input", "", "", "50 Hz", "`DynamicsCommand`s: desired "
             "dynamics, torque limits, gravity scale, base, contact wrench (abstract, "
             "optional)", "robodyn"),
    PortSpec("position_command", "input", "joints", "rad", "sampled at 50 Hz",
             "breadcrumb positions for the drives", _PACKET_INPUT),
    PortSpec("velocity_command", "input", "joints", "rad/s", "sampled at 50 Hz",
             "breadcrumb velocities (the drives extrapolate with them)", _PACKET_INPUT),
    PortSpec("stiffness", "input", "elastic", "N m/rad", "sampled at 50 Hz",
             "impedance stiffness", _PACKET_INPUT),
    PortSpec("damping", "input", "elastic", "N m s/rad", "sampled at 50 Hz",
             "impedance damping", _PACKET_INPUT),
    PortSpec("torque_limit", "input", "elastic", "N m", "sampled at 50 Hz",
             "feedback torque limit", _PACKET_INPUT),
    PortSpec("feedforward_torque", "input", "elastic", "N m", "sampled at 50 Hz",
             "feedforward torque", _PACKET_INPUT),
    PortSpec("gravity_torque", "input", "elastic", "N m", "sampled at 50 Hz",
             "gravity compensation torque", _PACKET_INPUT),
    PortSpec("position_measured", "output", "elastic", "rad", "5 kHz",
             "link angles as the drives sense them"),
    PortSpec("velocity_measured", "output", "elastic", "rad/s", "5 kHz",
             "link velocities as sensed"),
    PortSpec("torque_measured", "output", "elastic", "N m", "5 kHz",
             "spring torque, k x sensed deflection"),
    PortSpec("position_command", "output", "joints", "rad", "50 Hz",
             "Trajectory Manager's breadcrumbs", "robodyn"),
    PortSpec("velocity_command", "output", "joints", "rad/s", "50 Hz", "", "robodyn"),
    PortSpec("acceleration_command", "output", "joints", "rad/s^2", "50 Hz", "", "robodyn"),
    PortSpec("stiffness", "output", "elastic", "N m/rad", "50 Hz", "Desired Dynamics",
             "robodyn"),
    PortSpec("damping", "output", "elastic", "N m s/rad", "50 Hz", "Desired Dynamics",
             "robodyn"),
    PortSpec("torque_limit", "output", "elastic", "N m", "50 Hz",
             "blended feedback torque limit", "robodyn"),
    PortSpec("feedforward_torque", "output", "elastic", "N m", "50 Hz",
             "Inverse Dynamics M(q) a", "robodyn"),
    PortSpec("gravity_torque", "output", "elastic", "N m", "50 Hz",
             "Inverse Dynamics gravity, scaled", "robodyn"),
    PortSpec("deviation_ratio", "output", "elastic", "1", "50 Hz",
             "monitor's abs(e) k scale / limit (1: replan)", "robodyn"),
    PortSpec("contact_residual", "output", "elastic", "N m", "50 Hz",
             "spring torque the rigid model cannot explain (contact detection)", "robodyn"),
    PortSpec("monitor_status", "output", "", "", "50 Hz",
             "`MonitorStatus`: goals, plans, queue, events (abstract)", "robodyn"),
    PortSpec("feedback_torque", "output", "elastic", "N m", "5 kHz",
             "impedance feedback, after its limit"),
    PortSpec("torque_desired", "output", "elastic", "N m", "5 kHz",
             "impedance loop's torque command"),
    PortSpec("command_stale", "output", "elastic", "flag", "5 kHz",
             "1: the joint's breadcrumbs are too old (held, the watchdog)"),
    PortSpec("joint_fault", "output", "driven", "code", "5 kHz",
             "latched drive fault (0: none; codes in r2_drake.multiloop.current_loop)"),
    PortSpec("bridge_voltage", "output", "actuators", "V", "5 kHz",
             "every bridge's voltage command"),
    PortSpec("bridge_open", "output", "actuators", "flag", "5 kHz",
             "1: the drive opened its bridge"),
    PortSpec("load_cell_wrench", "output", "cells", "N m, N", "5 kHz",
             "six-axis load cells [t; f]", when="the variant has load cells"),
    PortSpec("end_effector_camera", "output", "tip x y z qw qx qy qz target valid captured",
             "m, 1, s", "20 Hz", "each leg gripper's camera: the nearest handrail in view, "
             "X_TG, its index, valid, capture time", when="the world has grasp targets"),
    PortSpec("grasp_latched", "output", "leg gripper tips", "flag", "50 Hz",
             "1: the gripper's grip is locked on a handrail (its switch)",
             when="the world has grasp targets"),
    PortSpec("query_object", "output", "", "", "", "SceneGraph's (for visualizers)"),
    PortSpec("truth_motor_current", "output", "actuators", "A", "5 kHz",
             "true winding currents"),
    PortSpec("truth_plant_state", "output", "plant", "", "5 kHz",
             "the MultibodyPlant's state"),
    PortSpec("truth_body_poses", "output", "", "", "5 kHz",
             "every body's pose in the world (abstract)"),
    PortSpec("truth_contact_results", "output", "", "", "5 kHz",
             "the plant's ContactResults (abstract)"),
    PortSpec("truth_obstacle_contact_force", "output", "fx fy fz norm", "N", "5 kHz",
             "contact force on the person's forearm", when="with an obstacle"),
    PortSpec("truth_tap_force", "output", "fx fy fz", "N", "5 kHz",
             "the person's tap on R2", when="with an obstacle"),
    PortSpec("truth_pen_contact_force", "output", "fx fy fz norm", "N", "5 kHz",
             "the board's contact force on the pen (world frame)",
             when="with a pen and a whiteboard"),
)


def port_specs(direction: str, mode: str) -> tuple[PortSpec, ...]:
    """The ports of `direction` a station of `mode` ("robodyn" or "external") exports."""
    return tuple(p for p in PORTS if p.direction == direction and p.mode in ("both", mode))


def markdown_table() -> str:
    """The README's port table, from `PORTS`."""
    modes = {"both": "both", "robodyn": "RoboDyn inside", "external": "external"}
    lines = ["| port | direction | columns | unit | rate | station | what |",
             "|---|---|---|---|---|---|---|"]
    for p in PORTS:
        what = p.what + (f" ({p.when})" if p.when else "")
        lines.append(f"| `{p.name}` | {p.direction} | {p.columns} | {p.unit} | {p.rate} | "
                     f"{modes[p.mode]} | {what} |")
    return "\n".join(lines)


def export_sensing(builder, side, chains, bridge_voltage, bridge_open, config,
                   elastic) -> tuple[dict, dict]:
    """Exports every output of the table that the drives and the plant produce from the
    station's inner `builder` (the load cells through `config.faults`' load_cell faults);
    returns the columns of each vector port and the inner output ports by name (the ones a
    RoboDyn inside the station connects to)."""
    plant = side.plant
    elastic = tuple(elastic)
    actuators = tuple(actuator_names(plant))
    driven = tuple(name for chain in chains for name in chain.joint_names)
    columns, ports = {}, {}

    def export(name, port, names=None):
        builder.ExportOutput(port, name)
        ports[name] = port
        if names is not None:
            columns[name] = tuple(names)

    elastic_chain = next(chain for chain in chains if chain.series_elastic)
    linear, impedance = elastic_chain.sensors.linear, elastic_chain.loops.impedance
    export("position_measured", linear.position_measured, elastic)
    export("velocity_measured", linear.velocity_measured, elastic)
    export("torque_measured", linear.torque_measured, elastic)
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
    cells = [cell for cell in LOAD_CELLS if plant.HasFrameNamed(cell, side.r2)]
    if cells:
        load_cell = builder.AddNamedSystem("load_cells", LoadCell(plant, cells, side.r2))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        load_cell.get_reaction_forces_input_port())
        export("load_cell_wrench",
               _with_cell_faults(builder, load_cell.get_wrench_output_port(), cells, config),
               [f"{cell}/{axis}" for cell in cells for axis in WRENCH_AXES])
    if side.camera is not None:
        export("end_effector_camera", side.camera.get_output_port(), side.camera.columns)
        export("grasp_latched", side.latch.get_output_port(), side.latch.grippers)
    export("query_object", side.scene_graph.get_query_output_port())
    export("truth_motor_current", side.electrics.get_motor_current_output_port(), actuators)
    export("truth_plant_state", plant.get_state_output_port(), plant.GetStateNames())
    export("truth_body_poses", plant.get_body_poses_output_port())
    export("truth_contact_results", plant.get_contact_results_output_port())
    if side.obstacle is not None:
        sensor = builder.AddNamedSystem("obstacle_contact_force", ContactForceSensor(
            plant, side.obstacle.model.body, side.r2))
        builder.Connect(plant.get_contact_results_output_port(),
                        sensor.get_contact_results_input_port())
        export("truth_obstacle_contact_force", sensor.get_contact_force_output_port(),
               ("fx", "fy", "fz", "norm"))
        export("truth_tap_force", side.obstacle.tap.get_force_output_port(),
               ("fx", "fy", "fz"))
    if config.robot.pen_gripper and side.world.whiteboard:
        pen = plant.GetBodyByName(PEN_BODY, plant.GetModelInstanceByName(PEN_MODEL))
        sensor = builder.AddNamedSystem("pen_contact_force", ContactForceSensor(
            plant, pen, plant.GetModelInstanceByName(side.world.whiteboard)))
        builder.Connect(plant.get_contact_results_output_port(),
                        sensor.get_contact_results_input_port())
        export("truth_pen_contact_force", sensor.get_contact_force_output_port(),
               ("fx", "fy", "fz", "norm"))
    return columns, ports


def _with_cell_faults(builder, wrench, cells, config):
    """The load cells' `wrench` as its readers see it: through a FaultInjector on the six
    channels of each cell that a load_cell fault names, else as it is."""
    for i, fault in enumerate(config.faults):
        if fault.signal == "load_cell" and fault.joint not in cells:
            raise ConfigError(f"faults[{i}].joint = {fault.joint!r}: the {config.robot.variant} "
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
