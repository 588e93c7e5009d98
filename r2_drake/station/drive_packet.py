"""The drives' 50 Hz packet: what the brainstem sends every drive (paper Fig. 4).

Breadcrumbs for every joint RoboDyn commands (position and velocity: the drives extrapolate
between packets with them) and, for the series-elastic drives, the impedance: stiffness,
damping, feedback torque limit, feedforward and gravity torques. One entry point per signal
(`DrivePacket.inputs`): RoboDyn inside the station connects its outputs there, and a station
built with `drive_commands: external` exports them as its input ports, so the same wiring
serves both.

Each entry point is a ZeroOrderHold that samples the packet every `robodyn_period`, one plant
step after RoboDyn's tick: the brainstem-to-drive link's transport. RoboDyn's outputs of a
tick settle over that tick's updates (the Trajectory Manager's unrestricted one, the blending
systems' discrete ones), so the drives take them whole at the next step, and a controller
whose outputs change at any instant is read as 50 Hz packets all the same (the drives take a
changed (q, v) as a new breadcrumb). From the holds each chain gets its part, through the
`command_link` fault injectors (`with_faults`) where faults are configured.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import InputPort
from pydrake.systems.primitives import MatrixGain, Multiplexer, ZeroOrderHold

from r2_drake import layout
from r2_drake.layout import selection_matrix
from r2_drake.station.config import StationConfig
from r2_drake.station.joint_control import Chain, with_faults

# The packet's signals: name -> the column set (`joints`: RoboDyn's joints, `elastic`: the
# series-elastic joints), in the order the station exports them.
PACKET = {"position_command": "joints", "velocity_command": "joints", "stiffness": "elastic",
          "damping": "elastic", "torque_limit": "elastic", "feedforward_torque": "elastic",
          "gravity_torque": "elastic"}
_IMPEDANCE = ("stiffness", "damping", "torque_limit", "feedforward_torque", "gravity_torque")


@dataclasses.dataclass(frozen=True)
class DrivePacket:
    inputs: dict[str, InputPort]  # signal -> its one entry point (PACKET's order)
    columns: dict[str, tuple[str, ...]]  # signal -> the names of its entries
    holds: dict[str, ZeroOrderHold]  # signal -> its sample hold

    def latch(self, root_context) -> None:
        """Every hold takes its input now: the packet at the start, before the first sample
        (call after `Simulator.Initialize()`, once the senders are initialized)."""
        for hold in self.holds.values():
            context = hold.GetMyMutableContextFromRoot(root_context)
            hold.SetVectorState(context, hold.get_input_port().Eval(context))

    def value(self, name: str, root_context) -> np.ndarray:
        """What the drives hold of signal `name` now."""
        hold = self.holds[name]
        return hold.get_output_port().Eval(hold.GetMyContextFromRoot(root_context))


def add_drive_packet(builder, chains: list[Chain], joints, elastic,
                     config: StationConfig) -> DrivePacket:
    """The packet's entry points, routed to every chain's breadcrumb input and to the
    series-elastic chain's impedance input."""
    joints, elastic = tuple(joints), tuple(elastic)
    sets = {"joints": joints, "elastic": elastic}
    holds = {}

    def hold(name, port):
        holds[name] = builder.AddNamedSystem(f"packet/{name}", ZeroOrderHold(
            config.robodyn_period, len(sets[PACKET[name]]), config.plant.multibody.time_step))
        builder.Connect(holds[name].get_output_port(), port)

    breadcrumbs = builder.AddNamedSystem("packet/breadcrumbs", Multiplexer([len(joints)] * 2))
    hold("position_command", breadcrumbs.get_input_port(0))
    hold("velocity_command", breadcrumbs.get_input_port(1))
    for chain in chains:
        S = selection_matrix(list(chain.joint_names), list(joints))
        select = builder.AddNamedSystem(f"{chain.name}/breadcrumbs",
                                        MatrixGain(np.kron(np.eye(2), S)))
        builder.Connect(breadcrumbs.get_output_port(0), select.get_input_port())
        builder.Connect(with_faults(builder, chain.name, "desired_state", select.get_output_port(),
                                    layout.desired_state(len(chain.joint_names)),
                                    chain.joint_names, config), chain.desired_state_input)
        if not chain.series_elastic:
            continue
        if chain.joint_names != elastic:
            raise ValueError(f"series-elastic chain order {chain.joint_names} != {elastic}")
        # Gathered in C++: one input of the 5 kHz ImpedanceLoop.
        impedance = builder.AddNamedSystem(f"{chain.name}/dynamics",
                                           Multiplexer([len(elastic)] * len(_IMPEDANCE)))
        for i, name in enumerate(_IMPEDANCE):
            hold(name, impedance.get_input_port(i))
        builder.Connect(with_faults(builder, chain.name, "dynamics", impedance.get_output_port(0),
                                    layout.dynamics(len(elastic)), chain.joint_names, config),
                        chain.loops.impedance.get_dynamics_input_port())
    names = [name for name in PACKET if name in holds]
    return DrivePacket({name: holds[name].get_input_port() for name in names},
                       {name: sets[PACKET[name]] for name in names},
                       {name: holds[name] for name in names})
