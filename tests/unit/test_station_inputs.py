"""The station's inputs: RoboDyn's commands by default, the drives' packet with
`drive_commands: external`, and what a caller who wires them wrong is told."""

import dataclasses
import unittest

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.station import add_station
from r2_drake.station.drive_packet import PACKET


def external_station():
    builder = DiagramBuilder()
    config = dataclasses.replace(cost_bench_config("legs"), drive_commands="external")
    return builder, add_station(builder, config)


class StationInputsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        builder = DiagramBuilder()
        cls.default = add_station(builder, cost_bench_config("legs"))
        cls.builder, cls.external = external_station()

    def test_the_inputs_of_each_mode(self):
        def inputs(station):
            return [station.diagram.get_input_port(i).get_name()
                    for i in range(station.diagram.num_input_ports())]

        self.assertEqual(inputs(self.default), ["monitor_command", "dynamics_command"])
        self.assertEqual(inputs(self.external), list(PACKET))
        # Named and ordered like the default station's outputs of the same names.
        for name in PACKET:
            self.assertEqual(self.external.columns(name), self.default.columns(name), name)
        self.assertIsNone(self.external.robodyn)
        self.assertFalse(self.external.diagram.HasOutputPort("monitor_status"))

    def test_a_vector_of_the_wrong_size_is_refused(self):
        source = self.builder.AddSystem(ConstantVectorSource(np.zeros(3)))
        n = len(self.external.columns("stiffness"))
        with self.assertRaisesRegex(ValueError, rf"station input 'stiffness' takes {n} "
                                                r"entries \['r2/left_leg/joint0'"):
            self.external.connect_input(self.builder, source.get_output_port(), "stiffness")

    def test_an_unknown_input_is_named(self):
        with self.assertRaisesRegex(ValueError, "station input 'monitor_command': the "
                                                "'external' station has the inputs"):
            self.external.input("monitor_command")

    def test_an_open_input_is_refused_at_the_start(self):
        builder, station = external_station()
        diagram = builder.Build()
        with self.assertRaisesRegex(ValueError, r"station inputs \['position_command', "
                                                r".*\] are not connected: a station with "
                                                "drive_commands: external"):
            station.simulator(diagram)


if __name__ == "__main__":
    unittest.main()
