"""The sweep's tables hold every kind of value a spec sweeps or a run reports: numbers,
per-step lists with gaps, and nested values (a handrail layout) as their JSON text."""

import json
import tempfile
import unittest
from pathlib import Path

import pyarrow.parquet as pq

from r2_drake.sweep.results import write_tables

LAYOUT = [[0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.05, -0.5]]


class SweepTablesTest(unittest.TestCase):
    def test_nested_swept_values_and_per_step_lists(self):
        rows = [{"run_id": "a", "world.handrails": LAYOUT, "grasp": [0.0003, None],
                 "steps": 2},
                {"run_id": "b", "world.handrails": None, "grasp": None, "steps": 1}]
        with tempfile.TemporaryDirectory() as tmp:
            parquet, text = write_tables(rows, Path(tmp))
            table = pq.read_table(parquet).to_pydict()
            csv_text = text.read_text()
        self.assertEqual(json.loads(table["world.handrails"][0]), LAYOUT)
        self.assertIsNone(table["world.handrails"][1])
        self.assertEqual(table["grasp"][0][0], 0.0003)
        self.assertNotEqual(table["grasp"][0][1], table["grasp"][0][1])  # the gap is NaN
        self.assertEqual(table["steps"], [2, 1])
        self.assertIn('"[[0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.05, -0.5]]"', csv_text)


if __name__ == "__main__":
    unittest.main()
