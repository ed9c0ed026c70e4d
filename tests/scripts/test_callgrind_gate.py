#!/usr/bin/python3
"""The benchmark regression gate's verdicts (bench/callgrind_gate.py) on synthetic dumps and
counts: a count that grew past the tolerance fails, one within it or lower passes, a kernel
without a baseline fails, and a dump is read the way callgrind writes it.

run: /usr/bin/python3 -B tests/scripts/test_callgrind_gate.py
"""
import contextlib
import io
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import callgrind_gate  # noqa: E402


def quiet(fn, *args):
    with contextlib.redirect_stdout(io.StringIO()) as out:
        result = fn(*args)
    return result, out.getvalue()


class Compare(unittest.TestCase):
    BASE = {"A": 1000, "B": 2000}

    def test_equal_counts_pass(self):
        failures, _ = quiet(callgrind_gate.compare, {"A": 1000, "B": 2000}, self.BASE, 0.02)
        self.assertEqual(failures, 0)

    def test_growth_within_tolerance_passes(self):
        failures, _ = quiet(callgrind_gate.compare, {"A": 1019, "B": 2000}, self.BASE, 0.02)
        self.assertEqual(failures, 0)

    def test_growth_past_tolerance_fails(self):
        failures, out = quiet(callgrind_gate.compare, {"A": 1021, "B": 2000}, self.BASE, 0.02)
        self.assertEqual(failures, 1)
        self.assertIn("FAIL: grew past 2 %", out)

    def test_fewer_instructions_pass_and_ask_for_a_new_baseline(self):
        failures, out = quiet(callgrind_gate.compare, {"A": 500, "B": 2000}, self.BASE, 0.02)
        self.assertEqual(failures, 0)
        self.assertIn("lower the baseline", out)

    def test_kernel_without_baseline_fails(self):
        failures, out = quiet(callgrind_gate.compare, {"A": 1000, "C": 5}, self.BASE, 0.02)
        self.assertEqual(failures, 1)
        self.assertIn("no baseline", out)


class ParseDump(unittest.TestCase):
    def write(self, text):
        f = tempfile.NamedTemporaryFile("w", suffix=".out", delete=False)
        f.write(text)
        f.close()
        self.addCleanup(os.remove, f.name)
        return f.name

    def test_client_request_dump(self):
        path = self.write("version: 1\ncreator: callgrind-3.19.0\ncmd: x --callgrind\n"
                          "desc: Trigger: Client Request: GreedyRound/110 x2\n"
                          "events: Ir\nfn=(1) main\n3 10\ntotals: 6262806\n")
        self.assertEqual(callgrind_gate.parse_dump(path), ("GreedyRound/110 x2", 6262806))

    def test_program_exit_dump_is_not_a_kernel(self):
        path = self.write("version: 1\ndesc: Trigger: Program termination\nsummary: 42\n")
        self.assertIsNone(callgrind_gate.parse_dump(path))


class UncountableHere(unittest.TestCase):
    """Only valgrind's stop at libhwy's RDTSCP (AMD hosts) is a program not counted here; any
    other failure of a benchmark program still fails the gate."""

    def run_of(self, code, stderr):
        return subprocess.CompletedProcess(args=[], returncode=code, stdout="", stderr=stderr)

    def test_only_libhwy_unrecognised_instruction(self):
        hwy = "valgrind: Unrecognised instruction at address 0x1f860522.\n at TimerResolution() (in libhwy.so.1.0.3)"
        self.assertTrue(callgrind_gate.uncountable_here(self.run_of(-4, hwy)))
        self.assertFalse(callgrind_gate.uncountable_here(self.run_of(-11, hwy)))
        self.assertFalse(callgrind_gate.uncountable_here(
            self.run_of(-4, "valgrind: Unrecognised instruction at address 0x1 (in rl_bench)")))
        self.assertFalse(callgrind_gate.uncountable_here(self.run_of(1, "abort")))


if __name__ == "__main__":
    unittest.main()
