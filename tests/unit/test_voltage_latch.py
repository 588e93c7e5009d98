"""VoltageLatch samples in the unrestricted phase, from the same context as the loops."""

import unittest

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ZeroOrderHold

from r2_drake.multiloop.voltage_latch import VoltageLatch

T = 0.002


class _Counter(LeafSystem):
    """Outputs its state, which its own unrestricted update (a loop's) raises by 1 a tick."""

    def __init__(self):
        super().__init__()
        index = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("y", index)
        self.DeclarePeriodicUnrestrictedUpdateEvent(T, 0.0, self._count)

    def _count(self, context, state):
        state.get_mutable_discrete_state(0).SetFromVector(
            context.get_discrete_state_vector().value() + 1.0)


def _held_after(hold, ticks):
    builder = DiagramBuilder()
    counter = builder.AddSystem(_Counter())
    builder.AddSystem(hold)
    builder.Connect(counter.get_output_port(), hold.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo((ticks - 0.5) * T)
    return hold.get_output_port().Eval(hold.GetMyContextFromRoot(simulator.get_context()))[0]


class VoltageLatchTest(unittest.TestCase):
    def test_holds_what_the_loops_saw(self):
        """At each tick the latch takes the value the counter's update started from (the
        law the loops' updates saw), where Drake's ZeroOrderHold takes the updated one."""
        for ticks in (1, 3):
            with self.subTest(ticks=ticks):
                self.assertEqual(_held_after(VoltageLatch(T, 1), ticks), ticks - 1.0)
                self.assertEqual(_held_after(ZeroOrderHold(T, 1), ticks), float(ticks))

    def test_set_held_is_the_output_until_the_first_sample(self):
        latch = VoltageLatch(T, 2)
        context = latch.CreateDefaultContext()
        latch.set_held(context, [1.5, -2.0])
        np.testing.assert_array_equal(latch.get_output_port().Eval(context), [1.5, -2.0])


if __name__ == "__main__":
    unittest.main()
