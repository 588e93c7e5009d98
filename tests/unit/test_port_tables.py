"""The README's and docs/architecture.md's port tables are `r2_drake.station.ports.PORTS`,
and `PORTS` is what a station exports (inputs and outputs, both modes)."""

import dataclasses
import unittest

from pydrake.systems.framework import DiagramBuilder

from r2_drake.station import add_station, load_station_config
from r2_drake.station.ports import port_specs
from tests.sim_scripts import load_sim


class PortTablesTest(unittest.TestCase):
    def test_the_documents_hold_the_table(self):
        renderer = load_sim("render_port_tables")
        for path in renderer.DOCUMENTS:
            with self.subTest(document=path.name):
                text = path.read_text()
                self.assertEqual(text, renderer.rendered(text),
                                 "run sims/render_port_tables.py")

    def test_the_table_is_what_a_station_exports(self):
        for mode in ("robodyn", "external"):
            with self.subTest(mode=mode):
                # interact's station (its person, the load cells) beside a handrail (the
                # gripper cameras and latch) and a board, a pen in a gripper: every port.
                config = load_station_config("interact.yaml")
                config = dataclasses.replace(
                    config, drive_commands=mode,
                    robot=dataclasses.replace(config.robot,
                                              pen_gripper="r2/left_leg/gripper/tip"),
                    world=dataclasses.replace(config.world, handrails=[[2.0, 0.0, 0.0, 0.0]],
                                              whiteboard=[2.0, 1.0, 0.7, 0.0, -1.57, 0.0]))
                station = add_station(DiagramBuilder(), config)
                diagram = station.diagram
                outputs = {diagram.get_output_port(i).get_name()
                           for i in range(diagram.num_output_ports())}
                inputs = {diagram.get_input_port(i).get_name()
                          for i in range(diagram.num_input_ports())}
                self.assertEqual(outputs, {p.name for p in port_specs("output", mode)})
                self.assertEqual(inputs, {p.name for p in port_specs("input", mode)})


if __name__ == "__main__":
    unittest.main()
