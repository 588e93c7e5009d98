"""CommandSender: a supervisor's commands, on their way into the station's command inputs.

A script acts between simulator steps; Drake systems talk through ports. The sender is the
bridge: a script calls `send_monitor` / `send_dynamics` on the sender's own context (it is a
system of the caller's diagram, not of the station), and the commands sit on its
`monitor_command` and `dynamics_command` outputs, wired to the station's inputs of the same
names, where the Trajectory Monitor and DynamicsCommands take each one once (by its id) the
moment it arrives. At every RoboDyn tick, in an unrestricted update at the same instant as
theirs, the sender empties its outputs: what it sent has been taken.
"""

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from r2_drake.robodyn.dynamics.dynamics_commands import DynamicsCommand
from r2_drake.robodyn.kinematics.records import MonitorCommand

_CHANNELS = ("monitor_command", "dynamics_command")


class CommandSender(LeafSystem):
    def __init__(self, period: float):
        super().__init__()
        self._pending = {name: self.DeclareAbstractState(AbstractValue.Make(()))
                         for name in _CHANNELS}
        self._last_id = self.DeclareAbstractState(AbstractValue.Make(0))
        for name, index in self._pending.items():
            self.DeclareAbstractOutputPort(
                name, lambda: AbstractValue.Make([]),
                lambda c, o, index=index: o.set_value(list(c.get_abstract_state(index)
                                                           .get_value())),
                {self.abstract_state_ticket(index)})
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._taken)

    def send_monitor(self, context, content, interrupt: bool = True) -> int:
        """Puts a goal, a Plan or a Resume on `monitor_command`; returns its command id."""
        return self._send(context, "monitor_command",
                          lambda ident: MonitorCommand(ident, content, interrupt))

    def send_dynamics(self, context, content) -> int:
        """Puts a dynamics target (`dynamics_commands.Set*`) on `dynamics_command`."""
        return self._send(context, "dynamics_command",
                          lambda ident: DynamicsCommand(ident, content))

    def _send(self, context, channel: str, make) -> int:
        ident = context.get_abstract_state(self._last_id).get_value() + 1
        context.get_mutable_abstract_state(self._last_id).set_value(ident)
        state = context.get_mutable_abstract_state(self._pending[channel])
        state.set_value((*state.get_value(), make(ident)))
        return ident

    def _taken(self, context, state):
        for index in self._pending.values():
            state.get_mutable_abstract_state(index).set_value(())


def add_command_sender(builder: DiagramBuilder, station) -> CommandSender:
    """A CommandSender in `builder`, wired to `station`'s command inputs."""
    sender = builder.AddNamedSystem(f"{station.config.name}_commands",
                                    CommandSender(station.config.robodyn_period))
    for name in _CHANNELS:
        builder.Connect(sender.GetOutputPort(name), station.input(name))
    return sender
