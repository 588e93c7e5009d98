"""VoltageLatch: the bridge's sample-and-hold for a drive slower than the plant step."""

from pydrake.systems.framework import LeafSystem


class VoltageLatch(LeafSystem):
    """Holds its input, sampled every `period`, as its output: Drake's ZeroOrderHold, but
    sampling in the unrestricted-update phase.

    .. pydrake_system::

        name: VoltageLatch
        input_ports:
        - u
        output_ports:
        - y

    The Multi-Loop loops and the plant update in that phase, from the tick's sample
    (`r2_drake/multiloop/__init__.py`). A ZeroOrderHold samples in a discrete update, after
    it: it would hold the law evaluated on the stepped plant and the loops' updated states, a
    voltage no loop's update saw. The output is the state (no feedthrough, served by Drake).
    """

    def __init__(self, period: float, size: int):
        super().__init__()
        self._input_port = self.DeclareVectorInputPort("u", size)
        self._held = self.DeclareDiscreteState(size)
        self.DeclareStateOutputPort("y", self._held)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._latch)

    def set_held(self, context, value) -> None:
        """What the latch holds until its first sample (a drive switched on holding a load)."""
        context.SetDiscreteState(self._held, value)

    def _latch(self, context, state):
        state.get_mutable_discrete_state(self._held).SetFromVector(
            self._input_port.Eval(context))
