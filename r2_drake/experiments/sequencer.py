"""A supervisor written as a plain Python generator, stepped by the experiment harness.

The generator yields what it waits for: a number of seconds, or a predicate of the current
time that must become true. Between yields it acts on RoboDyn (monitor goals, dynamics
commands) and on the world (grasps). The harness calls the sequencer every RoboDyn period;
it returns True once the generator is exhausted, which ends the run.
"""

from collections.abc import Callable, Generator

Wait = float | Callable[[float], bool]


class Sequencer:
    def __init__(self, script: Generator[Wait, None, None]):
        self._script = script
        self._until: Callable[[float], bool] = lambda t: True
        self.finished = False

    def __call__(self, t: float) -> bool:
        while not self.finished and self._until(t):
            try:
                wait = next(self._script)
            except StopIteration:
                self.finished = True
                break
            if callable(wait):
                self._until = wait
            else:
                deadline = t + float(wait)
                self._until = lambda now, deadline=deadline: now >= deadline - 1e-9
        return self.finished
