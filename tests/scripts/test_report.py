#!/usr/bin/python3
"""Tests of scripts/report (the report package) on tiny synthetic results folders (plain
unittest, headless).

run: /usr/bin/python3 -m unittest tests/scripts/test_report.py     (from the repository root)
 or: /usr/bin/python3 tests/scripts/test_report.py

The synthetic data are made so that the right answers are known by hand:
- average reward, |Tk| = 110 and 170: SAC > CoUAV-Pro > MASAC > DQN > GA (> RND at 110) with
  gaps far wider than the CIs -> the ordering is REPRODUCED at both scales; at 170 the rewards
  are the paper's (2.11, 2.05, 1.69, 1.60) -> the ratio claim on evaluation is REPRODUCED.
- collection rate at |Tk| = 170: DQN 0.50 above MASAC 0.40 with tight CIs -> NOT REPRODUCED,
  and the pair "MASAC > DQN" is reported as reversed with separate CIs.
- RND is not run at |Tk| = 170: the report says "not run" instead of failing.
- every cell has the five deviations -2, -1, 0, 1, 2 (times a step) around its mean, so the 95 %
  CI half-width is t(0.975, 4) * step * sqrt(2.5) / sqrt(5), computed by hand below.
"""
import importlib
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.normpath(os.path.join(HERE, "..", "..", "scripts"))
SCRIPT = os.path.join(SCRIPTS, "report")  # the package, run as a directory (its __main__.py)

os.environ.setdefault("MPLBACKEND", "Agg")
sys.dont_write_bytecode = True  # importing scripts/report must leave no __pycache__ behind


def load_report_module():
    """The report's statistics module, report.stats, imported from scripts/."""
    if SCRIPTS not in sys.path:
        sys.path.insert(0, SCRIPTS)
    return importlib.import_module("report.stats")


DEV = [-2, -1, 0, 1, 2]
# Student's t, 0.975 quantile, from printed tables.
T975 = {1: 12.706204736, 4: 2.776445105, 9: 2.262157163, 19: 2.093024054, 30: 2.042272456}

# method -> scale -> (mean, step of the deviations), per metric
MEANS = {
    "average_reward": {
        110: {"sac": 3.0, "couav-pro": 2.9, "masac": 2.4, "dqn": 2.0, "ga": 1.6, "rnd": 1.0},
        170: {"sac": 2.11, "couav-pro": 2.05, "masac": 1.69, "dqn": 1.60, "ga": 1.3},
    },
    "collection_rate": {
        110: {"sac": 0.70, "couav-pro": 0.68, "masac": 0.60, "dqn": 0.55, "ga": 0.50, "rnd": 0.40},
        170: {"sac": 0.60, "couav-pro": 0.58, "masac": 0.40, "dqn": 0.50, "ga": 0.35},
    },
    "completion_rate": {
        110: {"sac": 0.5, "couav-pro": 0.48, "masac": 0.45, "dqn": 0.42, "ga": 0.40, "rnd": 0.30},
        170: {"sac": 0.4, "couav-pro": 0.39, "masac": 0.35, "dqn": 0.33, "ga": 0.30},
    },
    "processing_time_s": {
        110: {"sac": 1400, "couav-pro": 1410, "masac": 1420, "dqn": 1430, "ga": 1440, "rnd": 1450},
        170: {"sac": 1400, "couav-pro": 1410, "masac": 1420, "dqn": 1430, "ga": 1440},
    },
    "energy_per_uav_j": {
        110: {"sac": 50000, "couav-pro": 50500, "masac": 51000, "dqn": 51500, "ga": 52000,
              "rnd": 53000},
        170: {"sac": 50000, "couav-pro": 50500, "masac": 51000, "dqn": 51500, "ga": 52000},
    },
    "uav_utilisation": {
        110: {"sac": 0.9, "couav-pro": 0.88, "masac": 0.85, "dqn": 0.8, "ga": 0.75, "rnd": 0.7},
        170: {"sac": 0.9, "couav-pro": 0.88, "masac": 0.85, "dqn": 0.8, "ga": 0.75},
    },
    "duplicate_visits": {
        110: {"sac": 0, "couav-pro": 10, "masac": 30, "dqn": 0, "ga": 0, "rnd": 0},
        170: {"sac": 0, "couav-pro": 12, "masac": 28, "dqn": 0, "ga": 0},
    },
    "satellite_messages": {
        110: {"sac": 2400, "couav-pro": 240, "masac": 0, "dqn": 2400, "ga": 2400, "rnd": 2400},
        170: {"sac": 2400, "couav-pro": 240, "masac": 0, "dqn": 2400, "ga": 2400},
    },
}
STEP = {"average_reward": 0.01, "collection_rate": 0.001, "completion_rate": 0.001,
        "processing_time_s": 0.5, "energy_per_uav_j": 10.0, "uav_utilisation": 0.001,
        "duplicate_visits": 0.5, "satellite_messages": 0.0}

METRICS_HEADER = "run_id,unit,method,scale,variant,seed,episode,phase,metric,value\n"
CURVES_HEADER = "run_id,unit,method,scale,variant,step,tag,value\n"


def value(metric, scale, method, episode):
    mean = MEANS[metric][scale][method]
    return mean + DEV[episode] * STEP[metric] if mean else 0.0  # zero stays zero (duplicates)


def write_results(folder, truncate_metrics=True):
    """Writes the synthetic folder; returns {'truncated_line': n, 'bad_curve_line': m}."""
    rows = []
    for metric, by_scale in MEANS.items():
        for scale, by_method in by_scale.items():
            for method in by_method:
                unit = f"{method}@{scale}"
                for ep in range(len(DEV)):
                    rows.append(f"r1,{unit},{method},{scale},default,7,{ep},eval,{metric},"
                                f"{value(metric, scale, method, ep)!r}\n")
    # CoUAV-Pro at two more values of T0 and under a GEO link, for the link figures.
    for variant, f in (("T0=5", 1.0), ("T0=20", 0.95), ("profile=geo;loss=0.1;T0=10", 0.9)):
        for ep in range(len(DEV)):
            for metric, v in (("average_reward", 2.9 * f), ("collection_rate", 0.68 * f),
                              ("satellite_bytes", 36000.0 * (10 / 5 if variant == "T0=5" else 1)),
                              ("duplicate_visits", 10.0 / f)):
                rows.append(f"r1,couav-pro@110:{variant},couav-pro,110,{variant},7,{ep},eval,"
                            f"{metric},{v + 0.01 * DEV[ep]!r}\n")
    with open(os.path.join(folder, "metrics.csv"), "w") as f:
        f.write(METRICS_HEADER)
        f.writelines(rows)
        truncated_line = 1 + len(rows) + 1
        if truncate_metrics:
            f.write("r1,sac@110,sac,110,default,7,5,eval,average_rew")  # no line break
    curve_rows = []
    for scale in (110, 170):
        for method in ("couav-pro", "sac", "masac", "dqn"):
            final = MEANS["average_reward"][scale][method]
            for step in range(20):
                v = final * (1.0 - 0.5 * math.exp(-step / 4.0))
                curve_rows.append(f"r1,{method}@{scale},{method},{scale},default,{step},"
                                  f"average_reward,{v!r}\n")
    bad_curve_line = 1 + len(curve_rows) + 1
    with open(os.path.join(folder, "training_curves.csv"), "w") as f:
        f.write(CURVES_HEADER)
        f.writelines(curve_rows)
        f.write("r1,sac@110,sac,110,default,20,average_reward,notanumber\n")
    with open(os.path.join(folder, "gaps.csv"), "w") as f:
        f.write("instance;seed;tasks\n1;2;3\n")  # wrong header: the file is ignored
    with open(os.path.join(folder, "units.csv"), "w") as f:
        f.write("unit,method,scale,variant,status,wall_s\n")
        f.write("sac@110,sac,110,default,done,12.5\n")
        f.write("rnd@170,rnd,170,default,failed,0.5\n")
    with open(os.path.join(folder, "plan.txt"), "w") as f:
        f.write("synthetic plan for test_report.py\n")
    with open(os.path.join(folder, "versions.txt"), "w") as f:
        f.write("couav test\n")
    with open(os.path.join(folder, "config.yaml"), "w") as f:
        f.write("seed: 7\nsharing:\n  sync_interval_steps: 10   # T0\nsatellite:\n"
                "  profile: ideal\n")
    return {"truncated_line": truncated_line, "bad_curve_line": bad_curve_line}


def run_report(folder):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, SCRIPT, folder], capture_output=True, text=True,
                          env=env, timeout=300)


CLAIM_RE = re.compile(r"^- \*\*(REPRODUCED|NOT REPRODUCED|PARTLY|NOT RUN)\*\* `([^`]+)` — (.*)$")


def claims_of(report):
    out = {}
    for line in report.splitlines():
        m = CLAIM_RE.match(line)
        if m:
            out[m.group(2)] = (m.group(1), m.group(3))
    return out


def table_after(report, title_fragment):
    """Rows (lists of cells) of the first markdown table after a line containing the fragment."""
    lines = report.splitlines()
    for i, line in enumerate(lines):
        if title_fragment in line:
            rows = []
            for ln in lines[i + 1:]:
                if ln.startswith("|"):
                    cells = [c.strip() for c in re.split(r"(?<!\\)\|", ln.strip())[1:-1]]
                    rows.append(cells)
                elif rows:
                    break
            return rows
    return []


class StatisticsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.mod = load_report_module()

    def test_t_quantiles_match_tables(self):
        for df, t in T975.items():
            self.assertAlmostEqual(self.mod.t_quantile(0.975, df), t, places=6, msg=f"df={df}")

    def test_confidence_interval_by_hand(self):
        # SAC's average reward at 110: 2.98, 2.99, 3.00, 3.01, 3.02
        values = [3.0 + d * 0.01 for d in DEV]
        mean = sum(values) / 5
        s = math.sqrt(sum((v - mean) ** 2 for v in values) / 4)  # = 0.01 * sqrt(2.5)
        half = T975[4] * s / math.sqrt(5)  # = 2.776445105 * 0.0158113883 / 2.2360679775
        self.assertAlmostEqual(half, 0.0196324316, places=9)
        n, m, h = self.mod.mean_ci(values)
        self.assertEqual(n, 5)
        self.assertAlmostEqual(m, 3.0, places=12)
        self.assertAlmostEqual(h, half, places=8)

    def test_single_value_has_no_interval(self):
        n, m, h = self.mod.mean_ci([1.5])
        self.assertEqual((n, m), (1, 1.5))
        self.assertTrue(math.isnan(h))

    def test_non_finite_values_are_left_out(self):
        n, m, _ = self.mod.mean_ci([1.0, float("inf"), 3.0])
        self.assertEqual((n, m), (2, 2.0))


class ReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.folder = cls.tmp.name
        cls.lines = write_results(cls.folder)
        cls.proc = run_report(cls.folder)
        path = os.path.join(cls.folder, "report.md")
        cls.report = ""
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                cls.report = f.read()
        cls.claims = claims_of(cls.report)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_exits_zero_despite_bad_optional_inputs(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)

    def test_figures_exist(self):
        for name in ("convergence", "overall", "communication", "link_tradeoff",
                     "link_degradation"):
            path = os.path.join(self.folder, "figures", name + ".png")
            self.assertTrue(os.path.exists(path), name)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", name)
        self.assertIn("![overall](figures/overall.png)", self.report)
        leftovers = [f for f in os.listdir(os.path.join(self.folder, "figures"))
                     if f.endswith(".tmp")]
        self.assertEqual(leftovers, [])

    def test_ordering_that_holds_is_reproduced(self):
        self.assertEqual(self.claims["ordering/average_reward/110"][0], "REPRODUCED")
        self.assertEqual(self.claims["ordering/average_reward/170"][0], "REPRODUCED")
        self.assertEqual(self.claims["ordering/collection_rate/110"][0], "REPRODUCED")

    def test_reversed_ordering_is_not_reproduced(self):
        verdict, text = self.claims["ordering/collection_rate/170"]
        self.assertEqual(verdict, "NOT REPRODUCED")
        self.assertRegex(text, r"reversed \(CIs separate\): [^;]*MASAC > DQN")
        self.assertEqual(self.claims["ordering/collection_rate"][0], "PARTLY")

    def test_method_not_run_is_said_so(self):
        verdict, text = self.claims["ordering/average_reward/170"]
        self.assertIn("RND not run", text)
        self.assertRegex(text, r"not run: [^;]*GA > RND")
        rows = table_after(self.report, "(`average_reward`;")
        rnd = [r for r in rows if r[0] == "RND"]
        self.assertEqual(rnd[0][1:], [rnd[0][1], "not run"])

    def test_ratio_claim_at_170(self):
        verdict, text = self.claims["ratio170/eval"]
        self.assertEqual(verdict, "REPRODUCED", text)
        self.assertIn("ratio 0.972", text)  # 2.05 / 2.11
        self.assertIn("ratio 0.801", text)  # 1.69 / 2.11
        self.assertIn("ratio 0.758", text)  # 1.60 / 2.11
        self.assertIn("ratio170/train", self.claims)

    def test_table_ci_equals_hand_computation(self):
        rows = table_after(self.report, "(`average_reward`;")
        self.assertEqual(rows[0][0], "method")
        sac = [r for r in rows if r[0] == "SAC"][0]
        m = re.match(r"([0-9.]+) ± ([0-9.]+)", sac[1])
        self.assertIsNotNone(m, sac)
        half = T975[4] * 0.01 * math.sqrt(2.5) / math.sqrt(5)  # 0.019632
        self.assertAlmostEqual(float(m.group(1)), 3.0, places=6)
        self.assertAlmostEqual(float(m.group(2)), half, delta=0.0005)
        self.assertIn("n = 5 episodes per cell", self.report)

    def test_truncated_line_is_reported(self):
        where = f"metrics.csv:{self.lines['truncated_line']}: truncated"
        self.assertIn(where, self.report)
        self.assertIn(where, self.proc.stderr)

    def test_non_numeric_value_is_reported(self):
        where = f"training_curves.csv:{self.lines['bad_curve_line']}: column 'value'"
        self.assertIn(where, self.report)

    def test_bad_optional_file_is_ignored_and_said_so(self):
        self.assertRegex(self.report, r"`gaps.csv`: unusable, ignored \(bad header")
        self.assertIn("Ignored inputs:", self.report)

    def test_other_claims(self):
        self.assertEqual(self.claims["duplicates"][0], "REPRODUCED")
        self.assertEqual(self.claims["less-communication"][0], "REPRODUCED")
        self.assertEqual(self.claims["sac-highest-collection"][0], "REPRODUCED")
        # DQN 0.55 at 110 is inside 50-70 %, MASAC 0.40 at 170 is not, and MASAC < DQN at 170
        self.assertEqual(self.claims["masac-dqn-around-60"][0], "NOT REPRODUCED")

    def test_wall_times_and_plan(self):
        self.assertIn("synthetic plan for test_report.py", self.report)
        self.assertIn("Total wall time of the units: 13.0 s", self.report)


class SweepOnlyTest(unittest.TestCase):
    """A sweep's results: every unit a named variant, none the default (the latency-sweep preset)."""

    def test_sweep_without_default_variant_gets_its_link_figures(self):
        with tempfile.TemporaryDirectory() as folder:
            rows = []
            for variant, f in (("profile=geo;loss=0;T0=5", 1.0), ("profile=geo;loss=0;T0=20", 0.9)):
                for ep in range(len(DEV)):
                    for metric, v in (("average_reward", 2.9 * f), ("satellite_bytes", 3.6e4 / f)):
                        rows.append(f"r1,couav-pro@110:{variant},couav-pro,110,{variant},7,{ep},"
                                    f"eval,{metric},{v + 0.01 * DEV[ep]!r}\n")
            # MASAC and SAC under the sweep's own variant names, not the default one.
            for method, variant, reward in (("masac", "no-link", 2.5), ("sac", "every-step", 3.5)):
                for ep in range(len(DEV)):
                    rows.append(f"r1,{method}@110:{variant},{method},110,{variant},7,{ep},eval,"
                                f"average_reward,{reward + 0.01 * DEV[ep]!r}\n")
            with open(os.path.join(folder, "metrics.csv"), "w") as f:
                f.write(METRICS_HEADER)
                f.writelines(rows)
            proc = run_report(folder)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            self.assertTrue(os.path.exists(os.path.join(folder, "report.md")))
            # No default-variant method: the communication figure is left out, not a crash.
            self.assertFalse(os.path.exists(os.path.join(folder, "figures", "communication.png")))
            with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
                report = f.read()
            self.assertIn("no unit of a method's default variant", report)
            # The trade-off table takes MASAC's and SAC's sweep variants as the references.
            rows = table_after(report, "### Performance vs link cost")
            by_method = {r[1]: r for r in rows}
            self.assertIn("MASAC no-link", by_method)
            self.assertTrue(by_method["MASAC no-link"][5].startswith("2.5"), by_method)
            self.assertTrue(by_method["SAC every-step"][5].startswith("3.5"), by_method)


class UnusableMetricsTest(unittest.TestCase):
    def test_bad_metrics_header_exits_non_zero(self):
        with tempfile.TemporaryDirectory() as folder:
            with open(os.path.join(folder, "metrics.csv"), "w") as f:
                f.write("run,method,value\nr1,sac,1.0\n")
            proc = run_report(folder)
            self.assertNotEqual(proc.returncode, 0)
            self.assertIn("metrics.csv:1: bad header", proc.stderr)
            with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
                self.assertIn("unusable", f.read())

    def test_missing_metrics_exits_non_zero(self):
        with tempfile.TemporaryDirectory() as folder:
            proc = run_report(folder)
            self.assertNotEqual(proc.returncode, 0)
            self.assertIn("metrics.csv", proc.stderr)

    def test_header_only_metrics_is_unusable(self):
        with tempfile.TemporaryDirectory() as folder:
            with open(os.path.join(folder, "metrics.csv"), "w") as f:
                f.write(METRICS_HEADER)
            self.assertNotEqual(run_report(folder).returncode, 0)


if __name__ == "__main__":
    unittest.main()
