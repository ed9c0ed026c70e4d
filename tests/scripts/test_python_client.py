"""The Python client (clients/python) against a running embedded system (`couav run --serve`):
the example starts a run, watches it to DONE and prints and writes its evaluation table, in
plaintext and with mutual TLS; a refused call raises CouavError naming the field; a repeated
Start is the same run. Needs $COUAV_BINARY and $COUAV_PYTHON_STUBS (set by ctest)."""
import csv
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
CLIENT = os.path.join(HERE, "..", "..", "clients", "python")
sys.path.insert(0, CLIENT)
import couav_client  # noqa: E402

BINARY = os.environ["COUAV_BINARY"]
SETS = ["--set", "world.num_tasks=20", "--set", "seed=4"]


class Served:
    """`couav run --serve` in a child process: its services' addresses, SIGTERM at the end."""

    def __init__(self, *extra):
        self.proc = subprocess.Popen([BINARY, "run", "--serve", "--method", "greedy", *SETS,
                                      *extra], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True)
        self.targets = {}
        serving = False
        for line in self.proc.stdout:  # the addresses, then "serving"
            words = line.split()
            if words == ["serving"]:
                serving = True
                break
            if len(words) == 2:
                self.targets[words[0]] = words[1]
        if not serving:
            code = self.proc.wait(timeout=30)
            raise RuntimeError(f"couav run --serve ended (status {code}) before it served")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.proc.terminate()
        self.proc.wait(timeout=30)


def run_example(served, run_id, tls=None, csv_path=None):
    args = [sys.executable, "-B", os.path.join(CLIENT, "example.py"),
            "--fleet", served.targets["fleet_sim"], "--metrics", served.targets["metrics_collector"],
            "--method", "greedy", "--eval-episodes", "3", "--run-id", run_id]
    if tls:
        args += ["--tls", tls]
    if csv_path:
        args += ["--csv", csv_path]
    return subprocess.run(args, capture_output=True, text=True, timeout=120)


class PythonClientTest(unittest.TestCase):
    def test_the_example_runs_watches_and_tabulates(self):
        with Served() as served, tempfile.TemporaryDirectory() as tmp:
            table = os.path.join(tmp, "table.csv")
            proc = run_example(served, "py-1", csv_path=table)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            self.assertIn("started py-1", proc.stdout)
            self.assertIn("RUN_STATE_RUNNING PHASE_EVAL episode 2", proc.stdout)
            self.assertIn("py-1: RUN_STATE_DONE, missed decisions 0", proc.stdout)
            with open(table, newline="") as f:
                rows = list(csv.reader(f))
            self.assertEqual(rows[0][0], "episode")
            self.assertIn("average_reward", rows[0])
            self.assertEqual([r[0] for r in rows[1:]], ["0", "1", "2"])
            # The module itself: what the example printed is what the collector holds.
            metrics = couav_client.Metrics(served.targets["metrics_collector"])
            names, got = metrics.table("py-1")
            reward = names.index("average_reward")
            column = rows[0].index("average_reward")
            self.assertEqual([g[1 + reward] for g in got], [float(r[column]) for r in rows[1:]])
            # A repeated Start is the same run; another request under its id is refused.
            fleet = couav_client.Fleet(served.targets["fleet_sim"])
            self.assertEqual(fleet.start("greedy", 0, 3, run_id="py-1"), "py-1")
            with self.assertRaises(couav_client.CouavError) as refused:
                fleet.start("greedy", 0, 4, run_id="py-1")
            self.assertIn("ALREADY_EXISTS", str(refused.exception))
            with self.assertRaises(couav_client.CouavError) as refused:
                fleet.start("no-such-method")
            self.assertIn("INVALID_ARGUMENT: method:", str(refused.exception))

    def test_the_example_speaks_mutual_tls(self):
        with tempfile.TemporaryDirectory() as tmp:
            keystore = os.path.join(tmp, "keystore")
            # The keystore is this test's fixture, not its subject (tests/unit/security_test
            # checks the keystore code under every sanitizer): no leak check on the tool.
            env = dict(os.environ)
            env["ASAN_OPTIONS"] = (env.get("ASAN_OPTIONS", "") + ":detect_leaks=0").lstrip(":")
            subprocess.run([BINARY, "security", "init", keystore], check=True,
                           capture_output=True, timeout=120, env=env)
            with Served("--tls", keystore) as served:
                proc = run_example(served, "py-tls", tls=keystore)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                self.assertIn("py-tls: RUN_STATE_DONE", proc.stdout)
                # Without the client identity the server lets nobody in.
                plain = couav_client.Fleet(served.targets["fleet_sim"])
                with self.assertRaises(couav_client.CouavError):
                    plain.status()


if __name__ == "__main__":
    unittest.main()
