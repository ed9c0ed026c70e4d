#!/usr/bin/python3
"""The report's MILP gap table (scripts/report/beyond.py milp_gap_lines) on hand-made gaps.csv
files: learners trained on the small instances (in distribution) and at a larger scale
(transfer) in rows of their own, with the mean gap over instances and training runs; an old
gaps.csv without the unit and training columns reads its learners as transfer."""
import os
import sys
import tempfile
import types
import unittest

sys.dont_write_bytecode = True
SCRIPTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts")
sys.path.insert(0, SCRIPTS)

from report import beyond, inputs, methods  # noqa: E402
from test_report import write_methods  # noqa: E402

NEW_HEADER = "instance,seed,tasks,uavs,method,objective,optimum,gap_percent,unit,training\n"
OLD_HEADER = "instance,seed,tasks,uavs,method,objective,optimum,gap_percent\n"


def setUpModule():
    """The method table as couav writes it into methods.csv (the gap table labels planners)."""
    with tempfile.TemporaryDirectory() as folder:
        write_methods(folder)
        methods.use_methods(inputs.read_table(folder, "methods.csv", inputs.METHODS_COLUMNS).rows)


def row(i, method, gap, unit="", training=None):
    optimum = 100.0
    objective = optimum * (1.0 - gap / 100.0)
    base = f"small-{i},{i},12,4,{method},{objective!r},{optimum!r},{gap!r}"
    return base + ("" if training is None else f",{unit},{training}") + "\n"


def gap_lines(text):
    with tempfile.TemporaryDirectory() as folder:
        with open(os.path.join(folder, "gaps.csv"), "w") as f:
            f.write(text)
        table = inputs.read_table(folder, "gaps.csv", inputs.GAPS_COLUMNS,
                                  optional=inputs.GAPS_OPTIONAL_COLUMNS)
    return "\n".join(beyond.milp_gap_lines(types.SimpleNamespace(gaps=table)))


def table_row(text, *cells):
    """The markdown table line whose first cells are `cells`, or None."""
    for line in text.splitlines():
        parts = [p.strip() for p in line.strip("|").split("|")]
        if parts[:len(cells)] == list(cells):
            return parts
    return None


class GapTableTest(unittest.TestCase):
    def test_training_kinds_get_rows_of_their_own(self):
        text = NEW_HEADER
        for i in (1, 2):
            text += row(i, "alns", 1.0, "", "none")
            text += row(i, "sac", 10.0 + i, "sac@12:small-instances/seed1", "in-distribution")
            text += row(i, "sac", 20.0 + i, "sac@12:small-instances/seed2", "in-distribution")
            text += row(i, "sac", 40.0, "sac@110/seed1", "transfer")
        out = gap_lines(text)
        planner = table_row(out, "12", "4", "ALNS", "— (planner)")
        inside = table_row(out, "12", "4", "SAC", "small instances")
        transfer = table_row(out, "12", "4", "SAC", "a larger scale (transfer)")
        self.assertIsNotNone(planner, out)
        self.assertIsNotNone(inside, out)
        self.assertIsNotNone(transfer, out)
        # mean of 11, 21, 12, 22 = 16.5 over 4 rows of 2 training runs
        self.assertTrue(inside[4].startswith("16.5"), inside)
        self.assertEqual(inside[5:7], ["4", "2"])
        self.assertTrue(transfer[4].startswith("40"), transfer)
        self.assertIn("measure **transfer**", out)

    def test_old_file_reads_learners_as_transfer(self):
        text = OLD_HEADER + row(1, "alns", 0.5) + row(1, "masac", 30.0) + row(2, "masac", 32.0)
        out = gap_lines(text)
        self.assertIsNotNone(table_row(out, "12", "4", "ALNS", "— (planner)"), out)
        masac = table_row(out, "12", "4", "MASAC", "a larger scale (transfer)")
        self.assertIsNotNone(masac, out)
        self.assertTrue(masac[4].startswith("31"), masac)


if __name__ == "__main__":
    unittest.main()
