"""Quantisation and seeded Gaussian noise for the plant's sensors (a helper, not a system).

Noise samples live in the sensor's discrete state, so a sensor's outputs stay direct
functions of the plant state at a tick plus that tick's noise (no added sample delay, and
outputs evaluated twice in a tick agree). A `NoiseStream` declares that state on its system:
an initialization event reseeds a numpy PCG64 generator from (seed, stream id) and draws
the first sample; a periodic update at the sensor period draws the next. A simulation is
therefore reproducible from `Simulator.Initialize()`; the generator is the system's (shared
by its contexts), which is why each Initialize reseeds it. Without any noise (all standard
deviations 0) nothing is declared and the outputs are noise-free.
"""

import numpy as np


def quantise(value, resolution: float):
    """Round to the nearest multiple of `resolution` [same unit] (0 leaves values as is)."""
    if resolution == 0.0:
        return value
    return np.round(value / resolution) * resolution


class NoiseStream:
    """Gaussian samples of standard deviation `std` (one per channel) held in `system`."""

    def __init__(self, system, std, *, seed: int, stream: int, period: float):
        self._std = np.asarray(std, dtype=float).reshape(-1)
        self._enabled = bool(np.any(self._std > 0))
        self._seed = (int(seed), int(stream))
        self._rng = np.random.default_rng(self._seed)
        self._zeros = np.zeros_like(self._std)
        self._zeros.flags.writeable = False
        if not self._enabled:
            return
        self._index = system.DeclareDiscreteState(self._std.size)
        system.DeclareInitializationDiscreteUpdateEvent(self._reseed)
        system.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._draw)

    @property
    def enabled(self) -> bool:
        return self._enabled

    def sample(self, context) -> np.ndarray:
        """This tick's noise (zeros when disabled)."""
        if not self._enabled:
            return self._zeros
        return context.get_discrete_state(self._index).value()

    def _reseed(self, context, discrete_state):
        self._rng = np.random.default_rng(self._seed)
        self._draw(context, discrete_state)

    def _draw(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._index).SetFromVector(
            self._std * self._rng.standard_normal(self._std.size))
