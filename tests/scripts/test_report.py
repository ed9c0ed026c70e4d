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
SeedsTest (below) has three training seeds of SAC and CoUAV-Pro and one ALNS run, and checks the
intervals across seeds, the paired differences and the flatten rule against computations of its
own.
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


def load_report_module(name="stats"):
    """A module of the report package (report.stats by default), imported from scripts/."""
    if SCRIPTS not in sys.path:
        sys.path.insert(0, SCRIPTS)
    return importlib.import_module("report." + name)


DEV = [-2, -1, 0, 1, 2]
# Student's t, 0.975 quantile, from printed tables.
T975 = {1: 12.706204736, 2: 4.302652730, 4: 2.776445105, 9: 2.262157163, 19: 2.093024054,
        30: 2.042272456, 59: 2.000995378}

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


# What `couav experiment` writes as methods.csv (the method table of libs/methods).
METHODS_CSV = ("name,label,learns,distributed,in_paper\n"
               "couav-pro,CoUAV-Pro,1,1,1\nsac,SAC,1,0,1\nmasac,MASAC,1,1,1\ndqn,DQN,1,0,1\n"
               "ga,GA,0,0,1\nrnd,RND,0,0,1\ngreedy,Greedy,0,0,0\nalns,ALNS,0,0,0\n"
               "alns-reward,ALNS (reward),0,0,0\n")


def write_methods(folder):
    with open(os.path.join(folder, "methods.csv"), "w") as f:
        f.write(METHODS_CSV)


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
    write_methods(folder)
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

    def test_prints_the_results_table_then_the_report_path(self):
        out = self.proc.stdout.splitlines()
        start = next(i for i, ln in enumerate(out) if ln.startswith("results ("))
        header = out[start + 1].split()
        self.assertEqual(header[:4], ["method", "|Tk|", "variant", "average"])
        rows = {tuple(ln.split()[:3]): ln for ln in out[start + 3:] if ln.strip()
                and not ln.startswith("report:")}
        # SAC's average reward at 110 is 3.000 +- 0.020 over its five synthetic episodes.
        self.assertRegex(rows[("SAC", "110", "default")], r"^SAC\s+110\s+default\s+3\.000 ± 0\.020 ")
        self.assertIn("over 5 scenarios (1 run)", rows[("SAC", "110", "default")])
        # Every variant has its row (CoUAV-Pro's sync intervals here).
        self.assertIn(("CoUAV-Pro", "110", "T0=5"), rows)
        self.assertTrue(out[-1].startswith("report: wrote " + os.path.join(self.folder,
                                                                          "report.md")))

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

    def test_old_headers_read_as_one_run_each(self):
        # training_curves.csv and units.csv without the seed column are a known format: no
        # header complaint, and a single-seed folder gets none of the seed sections.
        self.assertNotRegex(self.report, r"(training_curves|units)\.csv:1: header")
        self.assertNotIn("## Paired differences", self.report)
        self.assertNotIn("Where the training curves flatten", self.report)
        self.assertIn("n = 5 eval episodes", self.claims["ordering/average_reward/110"][1])
        self.assertIn("95 % CI over the evaluation scenarios of one training run", self.report)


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
            write_methods(folder)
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


# ----------------------------------------------------------------------------------------------
# Several training seeds: SAC and CoUAV-Pro with seeds 1-3, ALNS run once (seed 7), 20 shared
# held-out scenarios at |Tk| = 110 and 150. At 110 the seeds differ by tenths (intervals across
# seeds overlap although the 60 pooled rounds would separate them); at 150 by hundredths.
SEEDS = [1, 2, 3]
EVAL_EPISODES = 20
BASE = {"sac": {110: 3.0, 150: 3.2}, "couav-pro": {110: 2.85, 150: 2.6},
        "alns": {110: 4.0, 150: 4.1}}
SEED_OFFSET = {"sac": {1: -0.3, 2: 0.1, 3: 0.35}, "couav-pro": {1: 0.25, 2: -0.2, 3: 0.05},
               "alns": {7: 0.0}}
NAMES = {"sac": "SAC", "couav-pro": "CoUAV-Pro", "alns": "ALNS"}
STEP_AT = {"couav-pro": {1: 20, 2: 50, 3: 80}, "sac": {1: 30, 2: 60, 3: None}}  # None: a ramp


def seed_reward(method, scale, seed, ep):
    offset = SEED_OFFSET[method][seed] * (1.0 if scale == 110 else 0.1)
    scenario = 0.2 * (((ep * 7) % 20) / 19.0 - 0.5)  # the same for every method and seed
    noise = 0.01 * (((ep * 3 + seed * 5 + len(method)) % 7) - 3)
    return BASE[method][scale] + offset + scenario + noise


def seed_collection(method, scale, seed, ep):
    return 0.6 + (seed_reward(method, scale, seed, ep) - 3.0) / 10.0


def seed_curve(method, seed):
    """A step from 0.5 to 1.0 at episode T: by hand it flattens at T + 148 (MA(E - 100) has one
    0.5 left at E = T + 148: 0.99 vs 1.0 is under 2 %; at T + 147, 0.98 vs 1.0 is not); the
    ramp 1 + e/100 never flattens (its MA gains 1.0 per 100 episodes, over 25 % of MA < 4)."""
    t = STEP_AT[method][seed]
    return [1.0 + e / 100.0 if t is None else (0.5 if e < t else 1.0) for e in range(300)]


def seeds_of(method):
    return SEEDS if method != "alns" else [7]  # ALNS does not train: one run, the base seed


def write_seed_results(folder):
    write_methods(folder)
    with open(os.path.join(folder, "metrics.csv"), "w") as f:
        f.write(METRICS_HEADER)
        for method, scale in ((m, sc) for m in ("sac", "couav-pro", "alns") for sc in (110, 150)):
            for seed, ep in ((sd, ep) for sd in seeds_of(method) for ep in range(EVAL_EPISODES)):
                unit = f"{method}@{scale}" + (f"/seed{seed}" if method != "alns" else "")
                for metric, fn in (("average_reward", seed_reward),
                                   ("collection_rate", seed_collection)):
                    f.write(f"r2,{unit},{method},{scale},default,{seed},{ep},eval,{metric},"
                            f"{fn(method, scale, seed, ep)!r}\n")
    with open(os.path.join(folder, "training_curves.csv"), "w") as f:
        f.write("run_id,unit,method,scale,variant,seed,step,tag,value\n")
        for method, scale, seed in ((m, sc, sd) for m in ("sac", "couav-pro") for sc in (110, 150)
                                    for sd in SEEDS):
            for step, v in enumerate(seed_curve(method, seed)):
                f.write(f"r2,{method}@{scale}/seed{seed},{method},{scale},default,{seed},{step},"
                        f"average_reward,{v!r}\n")
    with open(os.path.join(folder, "units.csv"), "w") as f:
        f.write("unit,method,scale,variant,seed,status,wall_s\n")
        f.write("sac@110/seed1,sac,110,default,1,run,10.5\nalns@110,alns,110,default,7,run,2\n")


def by_seed(method, scale, fn=seed_reward):
    return {s: [fn(method, scale, s, ep) for ep in range(EVAL_EPISODES)] for s in seeds_of(method)}


def t_interval(values):
    """(mean, half-width) of the 95 % Student-t interval, from the printed t table."""
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, T975[n - 1] * sd / math.sqrt(n)


def across_seeds(per_seed):
    return t_interval([sum(v) / len(v) for v in per_seed.values()])


def cell_matches(test, cell, mean, half):
    """A report cell 'm ± h' equals (mean, half) to its printed decimals."""
    m = re.match(r"(-?[0-9.]+) ± ([0-9.]+)", cell)
    test.assertIsNotNone(m, cell)
    decimals = len(m.group(1).split(".")[1]) if "." in m.group(1) else 0
    test.assertAlmostEqual(float(m.group(1)), mean, delta=0.51 * 10 ** -decimals, msg=cell)
    test.assertAlmostEqual(float(m.group(2)), half, delta=0.51 * 10 ** -decimals, msg=cell)


class SeedStatisticsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.seeds = load_report_module("seeds")

    def series(self, method, scale):
        return {(f"{method}/seed{s}", s, ep): v for s, vals in by_seed(method, scale).items()
                for ep, v in enumerate(vals)}

    def test_mean_and_interval_across_seeds(self):
        s = self.seeds.seed_summary(self.series("sac", 110))
        mean, half = across_seeds(by_seed("sac", 110))
        self.assertEqual((s.kind, s.n, s.scenarios), ("seeds", 3, [20]))
        self.assertAlmostEqual(s.mean, mean, places=10)
        self.assertAlmostEqual(s.half, half, places=7)
        one = self.seeds.seed_summary(self.series("alns", 110))  # one run: over the scenarios
        mean, half = t_interval(by_seed("alns", 110)[7])
        self.assertEqual((one.kind, one.n), ("scenarios", 20))
        self.assertAlmostEqual(one.half, half, places=7)

    def test_paired_differences(self):
        a, b = by_seed("couav-pro", 110), by_seed("sac", 110)
        two = {k: v for k, v in self.series("sac", 110).items() if k[1] != 3}  # seeds 1, 2
        cases = [(self.series("sac", 110), lambda k: b[k], "seed by seed"),
                 (self.series("alns", 110), lambda k: by_seed("alns", 110)[7], "only run"),
                 (two, lambda k: [(b[1][e] + b[2][e]) / 2 for e in range(20)],
                  "seed-mean per scenario")]  # 2 seeds of b for 3 of a: b's mean per scenario
        for series_b, partner, pairing in cases:
            d = self.seeds.paired_difference(self.series("couav-pro", 110), series_b)
            mean, half = t_interval([sum(x - y for x, y in zip(a[k], partner(k))) / 20
                                     for k in SEEDS])
            self.assertEqual((d.kind, d.n, d.scenarios), ("seeds", 3, [20]))
            self.assertIn(pairing, d.pairing)
            self.assertAlmostEqual(d.mean, mean, places=10)
            self.assertAlmostEqual(d.half, half, places=7)

    def test_flatten_rule(self):
        def brute(y):  # the rule written out directly
            for e in range(100, len(y)):
                ma = sum(y[max(0, e - 49):e + 1]) / len(y[max(0, e - 49):e + 1])
                old = y[max(0, e - 149):e - 99]
                prev = sum(old) / len(old)
                if abs(ma - prev) < 0.02 * abs(prev):
                    return e
            return None
        for method, seed, expected in (("couav-pro", 1, 168), ("couav-pro", 2, 198),
                                       ("couav-pro", 3, 228), ("sac", 3, None)):
            y = seed_curve(method, seed)
            self.assertEqual(brute(y), expected)
            self.assertEqual(self.seeds.flatten_episode(dict(enumerate(y))), expected)
        self.assertEqual(self.seeds.flatten_episode({e: 2.0 for e in range(150)}), 100)
        self.assertEqual(self.seeds.flatten_summary([178, 208, None]),
                         ("208", "178 – not flat by the last episode", 2))

    def test_old_and_new_headers(self):
        inputs = load_report_module("inputs")
        cases = [(inputs.CURVES_COLUMNS, "run_id,unit,method,scale,variant,{}step,tag,value",
                  "r,u,sac,110,default,{}0,average_reward,1"),
                 (inputs.UNITS_COLUMNS, "unit,method,scale,variant,{}status,wall_s",
                  "u,sac,110,default,{}run,1")]
        with tempfile.TemporaryDirectory() as folder:
            for columns, header, row in cases:
                for seed in (None, 4):  # old header without the seed column, new one with it
                    extra = ("seed,", "4,") if seed else ("", "")
                    with open(os.path.join(folder, "t.csv"), "w") as f:
                        f.write(header.format(extra[0]) + "\n" + row.format(extra[1]) + "\n")
                    t = inputs.read_table(folder, "t.csv", columns,
                                          optional=inputs.OPTIONAL_COLUMNS)
                    self.assertEqual((t.status, t.problems, t.rows[0]["seed"]), ("ok", [], seed))


class SeedsReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        write_seed_results(cls.tmp.name)
        cls.proc = run_report(cls.tmp.name)
        with open(os.path.join(cls.tmp.name, "report.md"), encoding="utf-8") as f:
            cls.report = f.read()
        cls.claims = claims_of(cls.report)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_tables_carry_the_interval_across_seeds(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        for metric, fn in (("average_reward", seed_reward), ("collection_rate", seed_collection)):
            rows = {r[0]: r for r in table_after(self.report, f"(`{metric}`;")}
            self.assertEqual(rows["method"][-1], "95 % interval")
            for col, scale in ((1, 110), (2, 150)):
                cell_matches(self, rows["SAC"][col], *across_seeds(by_seed("sac", scale, fn)))
                cell_matches(self, rows["CoUAV-Pro"][col],
                             *across_seeds(by_seed("couav-pro", scale, fn)))
                cell_matches(self, rows["ALNS"][col], *t_interval(by_seed("alns", scale, fn)[7]))
            self.assertEqual(rows["SAC"][-1], "across 3 seeds")
            self.assertEqual(rows["ALNS"][-1], "over 20 scenarios (1 run)")

    def test_paired_differences_section(self):
        rows = table_after(self.report, "**average_reward** (a − b;")
        got = {(r[0], r[1]): r for r in rows}
        for a, b, scale in (("couav-pro", "sac", 110), ("couav-pro", "alns", 150),
                            ("sac", "alns", 110)):
            da, db = by_seed(a, scale), by_seed(b, scale)
            diffs = [sum(x - y for x, y in zip(da[k], db[k] if b != "alns" else db[7])) / 20
                     for k in SEEDS]
            row = got[(f"{NAMES[a]} − {NAMES[b]}", str(scale))]
            cell_matches(self, row[3], *t_interval(diffs))
            self.assertEqual(row[4:7], ["across 3 seeds", "3", "20"])
        self.assertIn("seed by seed", got[("CoUAV-Pro − SAC", "110")][7])
        self.assertEqual(got[("CoUAV-Pro − ALNS", "110")][7], "ALNS's only run")

    def test_flatten_table(self):
        rows = {(r[0], r[1]): r for r in table_after(self.report, "Where the training curves")}
        cp, sac = rows[("CoUAV-Pro", "110")], rows[("SAC", "150")]
        self.assertEqual(cp[3:7], ["3 of 3", "seed 1: 168 · seed 2: 198 · seed 3: 228", "198",
                                   "168 – 228"])
        self.assertEqual(sac[3:7], ["2 of 3", "seed 1: 178 · seed 2: 208 · seed 3: not flat",
                                    "208", "178 – not flat by the last episode"])
        self.assertIn("min–max over seeds", self.report)
        self.assertTrue(os.path.exists(os.path.join(self.tmp.name, "figures", "convergence.png")))

    def test_claims_use_the_intervals_across_seeds(self):
        verdict, text = self.claims["ordering/average_reward/110"]
        self.assertIn("n = 3 seeds (SAC, CoUAV-Pro)", text)
        # Across seeds the intervals overlap: SAC ≳ CoUAV-Pro holds only as ≈ ...
        self.assertRegex(text, r"holds as ≈ \(CIs overlap or n < 2\): SAC ≳ CoUAV-Pro")
        # ... although the 60 pooled rounds of each would give separate intervals.
        pooled = [t_interval(sum(by_seed(m, 110).values(), [])) for m in ("sac", "couav-pro")]
        self.assertGreater(pooled[0][0] - pooled[0][1], pooled[1][0] + pooled[1][1])
        self.assertRegex(self.claims["ordering/average_reward/150"][1],
                         r"holds \(CIs separate\): SAC ≳ CoUAV-Pro")
        self.assertIn("3 run(s), CI across runs, 300 episodes", self.report)

    def test_new_units_header(self):
        rows = table_after(self.report, "### Units and wall times")
        self.assertEqual(rows[0][:5], ["unit", "method", r"\|Tk\|", "variant", "seed"])
        self.assertEqual(rows[2][:5], ["sac@110/seed1", "SAC", "110", "default", "1"])
        self.assertIn("Total wall time of the units: 12.5 s", self.report)


class MethodsTableTest(unittest.TestCase):
    """The methods, their labels and kinds come from the results folder's methods.csv."""

    def report_of(self, methods_csv):
        with tempfile.TemporaryDirectory() as folder:
            write_results(folder)
            path = os.path.join(folder, "methods.csv")
            if methods_csv is None:
                os.remove(path)
            else:
                with open(path, "w") as f:
                    f.write(methods_csv)
            proc = run_report(folder)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
                return f.read()

    def test_labels_are_the_tables(self):
        report = self.report_of(METHODS_CSV.replace("sac,SAC,", "sac,Soft actor-critic,"))
        self.assertIn("| Soft actor-critic |", report)
        self.assertNotIn("| SAC |", report)

    def test_without_the_table_methods_are_names_and_no_claim_is_assessed(self):
        report = self.report_of(None)
        self.assertIn("methods.csv: no method table", report)
        self.assertIn("| sac |", report)
        self.assertEqual(list(claims_of(report)), ["methods"])
        self.assertEqual(claims_of(report)["methods"][0], "NOT RUN")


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


class ResultsFormatTest(unittest.TestCase):
    """format.txt: a folder of a newer format than the report reads is refused, nothing
    written; the current format and a folder without the file (older) are read."""

    def test_a_newer_format_is_refused_and_nothing_is_written(self):
        with tempfile.TemporaryDirectory() as folder:
            write_results(folder)
            with open(os.path.join(folder, "format.txt"), "w") as f:
                f.write("couav results format 2\n")
            proc = run_report(folder)
            self.assertEqual(proc.returncode, 1)
            self.assertIn("format.txt: results format 2; this report reads results format 1",
                          proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(folder, "report.md")))

    def test_a_line_that_is_no_format_is_refused(self):
        with tempfile.TemporaryDirectory() as folder:
            write_results(folder)
            with open(os.path.join(folder, "format.txt"), "w") as f:
                f.write("results v1\n")
            proc = run_report(folder)
            self.assertEqual(proc.returncode, 1)
            self.assertIn("format.txt: not a format line", proc.stderr)

    def test_the_current_format_and_a_folder_without_one_are_read(self):
        with tempfile.TemporaryDirectory() as folder:
            write_results(folder)
            self.assertEqual(run_report(folder).returncode, 0)
            with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
                self.assertIn("`format.txt`: results format 1 (missing", f.read())
            with open(os.path.join(folder, "format.txt"), "w") as f:
                f.write("couav results format 1\n")
            self.assertEqual(run_report(folder).returncode, 0)
            with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
                self.assertIn("`format.txt`: results format 1.", f.read())


class ProvenanceTest(unittest.TestCase):
    """timeline.csv: report.md gives the runs' start facts and lists what changed while they
    ran at the step it took effect; a folder without it says so."""

    HEADER = "run_id,unit,method,scale,variant,seed,phase,episode,step,source,kind,detail,facts\n"
    START = ('r,greedy@20,greedy,20,default,1,train,0,0,fleet_sim,start,"run r",'
             '"clock=lockstep; commit=abc1234; security=dds-security+grpc-mtls"\n')

    def report_of(self, timeline):
        with tempfile.TemporaryDirectory() as folder:
            write_results(folder)
            if timeline is not None:
                with open(os.path.join(folder, "timeline.csv"), "w") as f:
                    f.write(timeline)
            self.assertEqual(run_report(folder).returncode, 0)
            with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
                return f.read()

    def test_the_changes_are_listed_with_their_step(self):
        text = self.report_of(self.HEADER + self.START +
                              "r,greedy@20,greedy,20,default,1,eval,2,17,satellite_link,"
                              "impairment,uplink_latency_s 0.25 -> 0.6,\n")
        self.assertIn("### Provenance (timeline.csv)", text)
        self.assertIn("| commit | abc1234 |", text)
        self.assertIn("| security | dds-security+grpc-mtls |", text)
        self.assertIn("| greedy@20 | 1 | eval | 2 | 17 | satellite_link | impairment | "
                      "uplink_latency_s 0.25 -> 0.6 |", text)

    def test_live_runs_are_labelled_not_reproducible(self):
        live = self.START.replace("clock=lockstep", "clock=wall")
        self.assertIn("1 run(s) on the live clock", self.report_of(self.HEADER + live))
        self.assertNotIn("on the live clock", self.report_of(self.HEADER + self.START))

    def test_no_change_and_no_timeline_are_said(self):
        self.assertIn("Nothing changed while the runs ran", self.report_of(self.HEADER + self.START))
        self.assertIn("timeline.csv: not found", self.report_of(None))


if __name__ == "__main__":
    unittest.main()
