"""SensedNoise: each driver sensor's noise and resolution on the linear sensor signals."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake import layout
from r2_drake.errors import within
from r2_drake.plant.config import SensorConfig
from r2_drake.plant.sensor_noise import NoiseStream, quantise

# Noise stream ids, one per physical sensor (the phase currents' is 4).
_ENCODER_STREAM, _LINK_STREAM, _SPRING_STREAM = 1, 2, 3


class SensedNoise(LeafSystem):
    """Adds the sensors' seeded noise to the true linear signals and quantises them.

    .. pydrake_system::

        name: SensedNoise
        input_ports:
        - sensed_truth
        output_ports:
        - sensed

    Both ports are `layout.sensed` (n drives): sensed_truth from `linear_sensors`' gain,
    sensed what the loops read:

        motor_velocity    = truth + n_enc                       (motor_velocity_noise)
        position          = quantise(truth + n_link[:n], link_position_resolution)
        velocity          = truth + n_link[n:]                  (link_velocity_noise)
        spring_deflection = quantise(truth + n_spring, deflection_resolution)

    with one `NoiseStream` per sensor (the encoder, the link encoder's position and
    velocity, the spring encoder), seeded from (seed, stream id): a new sample every sensor
    period, held in discrete state so the outputs stay functions of this tick's plant state.
    """

    def __init__(self, n: int, config: SensorConfig, *, series_elastic: bool):
        super().__init__()
        within("SensorConfig", config.check)  # a system built alone: the class names the field
        self._layout = layout.sensed(n, series_elastic)
        self._n, self._series_elastic = n, series_elastic
        self._config = config

        def stream(std, ident):
            return NoiseStream(self, std, seed=config.seed, stream=ident, period=config.period)

        self._encoder = stream(np.full(n, config.motor_velocity_noise), _ENCODER_STREAM)
        self._link = stream(np.concatenate((np.full(n, config.link_position_noise),
                                            np.full(n, config.link_velocity_noise))),
                            _LINK_STREAM)
        self._spring = stream(np.full(n, config.deflection_noise), _SPRING_STREAM) \
            if series_elastic else None
        self._truth_port = self.DeclareVectorInputPort("sensed_truth", self._layout.size)
        self._sensed_port = self.DeclareVectorOutputPort(
            "sensed", self._layout.size, self._calc_sensed,
            {self._truth_port.ticket(), self.xd_ticket()})

    @staticmethod
    def needed(config: SensorConfig, series_elastic: bool) -> bool:
        """Whether any noise or quantisation applies to the linear signals."""
        values = [config.motor_velocity_noise, config.link_position_noise,
                  config.link_velocity_noise, config.link_position_resolution]
        if series_elastic:
            values += [config.deflection_noise, config.deflection_resolution]
        return any(v != 0.0 for v in values)

    def _calc_sensed(self, context, out):
        n, config = self._n, self._config
        truth = self._truth_port.Eval(context)
        link = self._link.sample(context)
        parts = [truth[:n] + self._encoder.sample(context),
                 quantise(truth[n:2 * n] + link[:n], config.link_position_resolution),
                 truth[2 * n:3 * n] + link[n:]]
        if self._series_elastic:
            parts.append(quantise(truth[3 * n:] + self._spring.sample(context),
                                  config.deflection_resolution))
        out.SetFromVector(np.concatenate(parts))

    def get_sensed_truth_input_port(self):
        return self._truth_port

    def get_sensed_output_port(self):
        return self._sensed_port
