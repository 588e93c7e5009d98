"""The README's and docs/architecture.md's port tables are `r2_drake.station.ports.PORTS`,
and `PORTS` is what a station exports (inputs and outputs, both modes)."""

import dataclasses
import importlib.util
import unittest
from pathlib import Path

from pydrake.systems.framework import DiagramBuilder

from r2_drake.station import add_station, load_station_config
from r2_drake.station.ports import port_specs

RENDER = Path(__file__).resolve().parents[2] / "sims" / "render_port_tables.py"


def load_renderer():
    spec = importlib.util.spec_from_file_location("render_port_tables", RENDER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class PortTablesTest(unittest.TestCase):
    def test_the_documents_hold_the_table(self):
        renderer = load_renderer()
        for path in renderer.DOCUMENTS:
            with self.subTest(document=path.name):
                text = path.read_text()
                self.assertEqual(text, renderer.rendered(text),
                                 "run sims/render_port_tables.py")

    def test_the_table_is_what_a_station_exports(self):
        for mode in ("robodyn", "external"):
            with self.subTest(mode=mode):
                # interact's station (its person, the load cells) beside a handrail (the
                # gripper cameras and latch): every port.
                config = load_station_config("interact.yaml")
                config = dataclasses.replace(
                    config, drive_commands=mode,
                    world=dataclasses.replace(config.world, handrails=[[2.0, 0.0, 0.0, 0.0]]))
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
