#!/usr/bin/python3
"""Figures and report.md from one experiment's results (issue 6, "Outputs").

usage: scripts/report.py RESULTS_DIR

Reads what `couav experiment` wrote into RESULTS_DIR (metrics.csv, training_curves.csv,
optional gaps.csv, plan.txt, config.yaml, versions.txt, units.csv) and writes, atomically
(temporary file in the same folder, then os.replace):

  figures/convergence.png      reward vs training episode, CoUAV-Pro, SAC, MASAC, DQN, per scale
  figures/overall.png          the paper's six criteria, grouped bars with 95 % CIs
  figures/communication.png    duplicate visits, satellite messages, bytes, cost (when present)
  figures/link_tradeoff.png    performance vs link use: CoUAV-Pro per T0, MASAC, SAC (when present)
  figures/link_degradation.png CoUAV-Pro per link profile and loss rate (when present)
  report.md                    what was run, tables of mean +- 95 % CI, figures, claims

Every statistic is over evaluation episodes (phase "eval") of the "default" variant unless
stated; the 95 % confidence interval of a mean is Student's t: mean +- t(0.975, n-1) s / sqrt(n)
with s the sample standard deviation (n - 1 in the denominator).

A missing or malformed input (bad header, wrong field count, non-numeric value, a last line
without its line break) is reported with file and line, and the bad rows or files are ignored.
Exit status: 0 on success, 1 if metrics.csv is missing or unusable (a report.md saying so is
still written), 2 on a usage error. Debian's python3 with matplotlib (Agg) and numpy only.
"""
import csv
import io
import math
import os
import re
import sys
import tempfile
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# ----------------------------------------------------------------------------------------------
# Constants: methods, criteria, the paper's numbers

# The paper's claimed ordering, best first: SAC >~ CoUAV-Pro > MASAC > DQN > GA > RND (§VI-B).
PAPER_ORDER = ["sac", "couav-pro", "masac", "dqn", "ga", "rnd"]
PAPER_METHODS = ["couav-pro", "sac", "masac", "dqn", "ga", "rnd"]  # plotting order
DRL_METHODS = ["couav-pro", "sac", "masac", "dqn"]
CENTRAL_METHODS = ["sac", "dqn", "ga", "rnd"]
REFERENCE = "alns"
KNOWN_METHODS = PAPER_METHODS + ["alns", "greedy"]
PAPER_SCALES = [110, 150, 170]
NAMES = {"couav-pro": "CoUAV-Pro", "sac": "SAC", "masac": "MASAC", "dqn": "DQN", "ga": "GA",
         "rnd": "RND", "alns": "ALNS", "greedy": "Greedy"}
COLOURS = {"couav-pro": "tab:red", "sac": "tab:blue", "masac": "tab:orange", "dqn": "tab:green",
           "ga": "tab:purple", "rnd": "tab:gray", "alns": "black", "greedy": "tab:brown"}

# (metric, label, higher is better). Direction from the paper's text (§VI-B): it calls lower
# processing time ("not only achieves lower task processing times") and lower energy ("SAC
# exhibits the lowest energy consumption ... GA and RND have higher energy") better.
CRITERIA = [
    ("average_reward", "Average reward", True),
    ("collection_rate", "Task collection rate", True),
    ("completion_rate", "Task completion rate", True),
    ("processing_time_s", "Average task processing time (s)", False),
    ("energy_per_uav_j", "Average energy per UAV (J)", False),
    ("uav_utilisation", "UAV utilisation rate", True),
]
CRITERION_LABEL = {m: lab for m, lab, _ in CRITERIA}
METRIC_LABEL = {
    "tasks_collected": "Tasks collected", "tasks_completed": "Tasks completed",
    "duplicate_visits": "Duplicate visits per round", "encounters": "U2U encounters per round",
    "satellite_messages": "Satellite messages per round",
    "satellite_bytes": "Satellite bytes per round",
    "satellite_cost": "Satellite cost per round (cost units)",
    "satellite_lost": "Satellite messages lost per round", "steps": "Steps per round",
    "decisions": "Decisions per round", "objective": "§IV objective",
    "total_reward": "Total reward (all stations)", "missed_steps": "Missed station-steps",
    "missed_decisions": "Missed decisions", "contact_probability": "Contact probability p",
    "decay_gap_measured": "Decay gap, measured", "decay_gap_expected": "Decay gap E(ΔV), expected",
}
CLAIM_LABEL = {"average_reward": "average reward", "collection_rate": "task collection rate",
               "completion_rate": "task completion rate",
               "processing_time_s": "task processing time", "energy_per_uav_j": "energy per UAV",
               "uav_utilisation": "UAV utilisation"}
METRIC_ORDER = [m for m, _, _ in CRITERIA] + [
    "tasks_collected", "tasks_completed", "duplicate_visits", "encounters", "satellite_messages",
    "satellite_bytes", "satellite_cost", "satellite_lost", "steps", "decisions", "objective",
    "total_reward", "missed_steps", "missed_decisions", "contact_probability",
    "decay_gap_measured", "decay_gap_expected"]
COMM_METRICS = [("duplicate_visits", "Duplicate visits per round"),
                ("satellite_messages", "Satellite messages per round"),
                ("satellite_bytes", "Satellite bytes per round"),
                ("satellite_cost", "Satellite cost per round (cost units)")]

PAPER_REWARD_170 = {"couav-pro": 2.05, "sac": 2.11, "masac": 1.69, "dqn": 1.60}
APPROACH_TOLERANCE = 0.05  # "approaches SAC": within 5 % of SAC's mean, or overlapping CIs
AROUND_60_BAND = (0.5, 0.7)  # "task collection rates around 60 %": 60 +- 10 points
PAPER_EPISODES = 400

# Input files and their columns (name, type)
METRICS_COLUMNS = [("run_id", str), ("unit", str), ("method", str), ("scale", int),
                   ("variant", str), ("seed", int), ("episode", int), ("phase", str),
                   ("metric", str), ("value", float)]
CURVES_COLUMNS = [("run_id", str), ("unit", str), ("method", str), ("scale", int),
                  ("variant", str), ("step", int), ("tag", str), ("value", float)]
GAPS_COLUMNS = [("instance", str), ("seed", int), ("tasks", int), ("uavs", int),
                ("method", str), ("objective", float), ("optimum", float),
                ("gap_percent", float)]
UNITS_COLUMNS = [("unit", str), ("method", str), ("scale", int), ("variant", str),
                 ("status", str), ("wall_s", float)]

MAX_PROBLEMS_LISTED = 40  # per file, in report.md (all go to stderr)


def name_of(method):
    return NAMES.get(method, method)


def norm_method(text):
    """couav_pro, CoUAV-Pro, couav-pro -> couav-pro."""
    return text.strip().lower().replace("_", "-").replace(" ", "-")


# ----------------------------------------------------------------------------------------------
# Statistics: Student's t quantile without scipy

def _betacf(a, b, x):
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def betainc(a, b, x):
    """Regularised incomplete beta I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbeta = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
    front = math.exp(lbeta + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_cdf(t, df):
    x = df / (df + t * t)
    tail = 0.5 * betainc(df / 2.0, 0.5, x)
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p, df):
    """Inverse CDF of Student's t with df degrees of freedom (df may be fractional), p in (0,1)."""
    if not 0.0 < p < 1.0 or not df > 0:
        raise ValueError("t_quantile: p in (0, 1) and df > 0 required")
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        hi *= 2.0
        if hi > 1e12:
            return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


class Summary:
    """Mean and 95 % t confidence interval of finite values; half = nan when n < 2."""

    def __init__(self, values):
        finite = [v for v in values if math.isfinite(v)]
        self.excluded = len(values) - len(finite)
        self.n = len(finite)
        self.mean = math.fsum(finite) / self.n if self.n else math.nan
        if self.n >= 2:
            var = math.fsum((v - self.mean) ** 2 for v in finite) / (self.n - 1)
            self.sd = math.sqrt(var)
            self.half = t_quantile(0.975, self.n - 1) * self.sd / math.sqrt(self.n)
        else:
            self.sd = math.nan
            self.half = math.nan
        self.lo = self.mean - self.half if self.n >= 2 else self.mean
        self.hi = self.mean + self.half if self.n >= 2 else self.mean

    @property
    def has_ci(self):
        return self.n >= 2 and math.isfinite(self.half)


def mean_ci(values):
    """(n, mean, half-width) of the 95 % t interval; half-width nan for n < 2."""
    s = Summary(values)
    return s.n, s.mean, s.half


def ratio_ci(a, b):
    """Ratio of means a/b with a delta-method 95 % interval; t with Welch-Satterthwaite df.
    Returns (ratio, half) or (nan, nan)."""
    if a is None or b is None or a.n == 0 or b.n == 0 or b.mean == 0:
        return math.nan, math.nan
    r = a.mean / b.mean
    if not (a.has_ci and b.has_ci):
        return r, math.nan
    va = (a.sd ** 2 / a.n) / b.mean ** 2
    vb = (a.mean ** 2) * (b.sd ** 2 / b.n) / b.mean ** 4
    var = va + vb
    if var == 0:
        return r, 0.0
    df = var ** 2 / ((va ** 2) / (a.n - 1) + (vb ** 2) / (b.n - 1))
    return r, t_quantile(0.975, df) * math.sqrt(var)


# ----------------------------------------------------------------------------------------------
# Formatting

def fmt_num(x, digits=4):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0:
        return "0"
    if abs(x) >= 1e6 or abs(x) < 1e-3:
        return f"{x:.{digits - 1}e}"
    dec = max(0, digits - 1 - int(math.floor(math.log10(abs(x)))))
    return f"{x:.{dec}f}"


def decimals_for(half):
    """Decimals that show two significant digits of the CI half-width."""
    if not math.isfinite(half) or half <= 0:
        return None
    return min(8, max(0, 1 - int(math.floor(math.log10(half)))))


def fmt_ci(s, with_n=False):
    """'mean ± half' (two significant digits of the half-width), 'not run' for no data."""
    if s is None or s.n == 0:
        return "not run"
    if not s.has_ci:
        text = f"{fmt_num(s.mean)} (no CI)"
    elif s.half == 0:
        text = f"{s.mean:.6g} ± 0"
    else:
        dec = decimals_for(s.half)
        if abs(s.mean) >= 1e6 or abs(s.half) >= 1e6:
            text = f"{s.mean:.4g} ± {s.half:.2g}"
        else:
            text = f"{s.mean:.{dec}f} ± {s.half:.{dec}f}"
    if with_n:
        text += f" (n={s.n})"
    return text


def md_table(header, rows):
    out = ["| " + " | ".join(str(c).replace("|", "\\|") for c in header) + " |",
           "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |")
    return out


# ----------------------------------------------------------------------------------------------
# Atomic output

def write_atomically(path, data):
    """Write bytes to a temporary file in the same folder, fsync, os.replace, fsync the folder."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def save_figure(fig, path):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    write_atomically(path, buf.getvalue())


# ----------------------------------------------------------------------------------------------
# Reading CSVs robustly

def printable(text, limit=60):
    """A snippet of input for a message: non-printable characters as '?', at most limit chars."""
    text = "".join(c if c.isprintable() and c != "\ufffd" else "?" for c in text)
    return text if len(text) <= limit else text[:limit] + "..."


class Problem:
    def __init__(self, file, line, message):
        self.file, self.line, self.message = file, line, message

    def __str__(self):
        where = f"{self.file}:{self.line}" if self.line else self.file
        return f"{where}: {self.message}"


class Table:
    """One CSV input: status 'ok', 'missing' or 'unusable'; rows of dicts with '_line'."""

    def __init__(self, name):
        self.name = name
        self.status = "missing"
        self.rows = []
        self.problems = []
        self.ignored_rows = 0
        self.reason = ""

    def problem(self, line, message, row_ignored=True):
        self.problems.append(Problem(self.name, line, message))
        if row_ignored:
            self.ignored_rows += 1

    def unusable(self, line, message):
        self.status = "unusable"
        self.reason = message.split(":")[0]
        self.rows = []
        self.problems.append(Problem(self.name, line, message))


def read_table(folder, name, columns, validate=None):
    t = Table(name)
    path = os.path.join(folder, name)
    if not os.path.exists(path):
        t.reason = "file not found"
        return t
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        t.unusable(0, f"cannot read: {e}")
        return t
    bad_lines = set()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        t.problem(line, f"invalid UTF-8 (byte {e.start}); rows with undecodable bytes ignored",
                  row_ignored=False)
        text = raw.decode("utf-8", errors="replace")
        for i, ln in enumerate(text.split("\n"), start=1):
            if "\ufffd" in ln:
                bad_lines.add(i)
    if text.startswith("\ufeff"):
        text = text[1:]
    if not text.strip():
        t.unusable(1, "empty file (no header)")
        return t
    truncated = not text.endswith("\n")

    # Records with the physical line each starts on.
    records = []
    reader = csv.reader(io.StringIO(text, newline=""))
    prev_end = 0
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as e:
            t.problem(prev_end + 1, f"CSV syntax error: {e}")
            prev_end = reader.line_num
            continue
        records.append((prev_end + 1, reader.line_num, row))
        prev_end = reader.line_num
    if truncated and records:
        start, _, row = records.pop()
        if start == 1:
            t.unusable(1, "truncated: the header line has no line break and nothing follows")
            return t
        t.problem(start, "truncated last line (the file does not end with a line break): "
                         f"'{printable(','.join(row))}' ignored")

    header_line, _, header = records[0]
    header = [h.strip() for h in header]
    expected = [c for c, _ in columns]
    if header != expected:
        missing = [c for c in expected if c not in header]
        if missing:
            got = printable(",".join(header), 120)
            t.unusable(header_line, f"bad header: expected '{','.join(expected)}', got "
                                    f"'{got}' (missing: {', '.join(missing)})")
            return t
        got = printable(",".join(header), 200)
        t.problem(header_line, f"header '{got}' differs from the expected "
                               f"'{','.join(expected)}'; columns matched by name",
                  row_ignored=False)
    index = {c: header.index(c) for c in expected}
    t.status = "ok"
    for start, end, row in records[1:]:
        if not row or (len(row) == 1 and not row[0].strip()):
            continue  # blank line
        if start in bad_lines:
            t.problem(start, "undecodable bytes; row ignored")
            continue
        if len(row) != len(header):
            span = f" (spans lines {start}–{end}: an unbalanced quote?)" if end > start else ""
            t.problem(start, f"{len(row)} fields, expected {len(header)}{span}; row ignored")
            continue
        rec = {"_line": start}
        ok = True
        for c, typ in columns:
            cell = row[index[c]].strip()
            if typ is str:
                rec[c] = cell
                continue
            try:
                if typ is int:
                    rec[c] = int(cell)
                else:
                    if cell == "":
                        raise ValueError
                    rec[c] = float(cell)
            except ValueError:
                kind = "an integer" if typ is int else "a number"
                t.problem(start,
                          f"column '{c}': '{printable(cell, 40)}' is not {kind}; row ignored")
                ok = False
                break
        if not ok:
            continue
        if validate is not None:
            msg = validate(rec)
            if msg:
                t.problem(start, msg + "; row ignored")
                continue
        t.rows.append(rec)
    return t


def validate_metric_row(rec):
    for c in ("unit", "method", "metric"):
        if not rec[c]:
            return f"empty '{c}'"
    if rec["phase"] not in ("train", "eval"):
        return f"phase {rec['phase']!r} is not 'train' or 'eval'"
    if rec["scale"] <= 0:
        return f"scale {rec['scale']} is not positive"
    if rec["episode"] < 0:
        return f"episode {rec['episode']} is negative"
    return None


def validate_curve_row(rec):
    for c in ("unit", "method", "tag"):
        if not rec[c]:
            return f"empty '{c}'"
    if rec["step"] < 0:
        return f"step {rec['step']} is negative"
    return None


def read_text(folder, name):
    path = os.path.join(folder, name)
    try:
        with open(path, "rb") as f:
            return f.read().decode("utf-8", errors="replace")
    except OSError:
        return None


def flatten_yaml(text):
    """Dotted keys -> scalar text of a YAML mapping as couav's config dump writes it (indented
    'key: value  # comment'). Lists and anything fancier are kept as their text."""
    out = {}
    stack = []  # (indent, key)
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        m = re.match(r"^(\s*)([A-Za-z0-9_.\-]+):\s*(.*?)\s*$", line)
        if not m:
            continue
        indent, key, value = len(m.group(1)), m.group(2), m.group(3)
        if " #" in value or value.startswith("#"):
            value = value.split("#", 1)[0].strip() if value.startswith("#") else \
                value[:value.index(" #")].strip()
        while stack and stack[-1][0] >= indent:
            stack.pop()
        path = ".".join([k for _, k in stack] + [key])
        if value == "":
            stack.append((indent, key))
        else:
            out[path] = value.strip("'\"")
    return out


def parse_variant(variant):
    """'profile=geo;loss=0.1;T0=10' -> {'profile': 'geo', 'loss': 0.1, 't0': 10.0}."""
    out = {}
    if variant in ("", "default"):
        return out
    for part in variant.split(";"):
        if "=" not in part:
            if part.strip():
                out[part.strip().lower()] = True
            continue
        k, v = part.split("=", 1)
        k = k.strip().lower()
        v = v.strip()
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v.lower()
    return out


# ----------------------------------------------------------------------------------------------
# The data

class Data:
    def __init__(self, folder):
        self.folder = folder
        self.metrics = read_table(folder, "metrics.csv", METRICS_COLUMNS, validate_metric_row)
        self.curves_table = read_table(folder, "training_curves.csv", CURVES_COLUMNS,
                                       validate_curve_row)
        self.gaps = read_table(folder, "gaps.csv", GAPS_COLUMNS)
        self.units = read_table(folder, "units.csv", UNITS_COLUMNS)
        self.plan = read_text(folder, "plan.txt")
        self.versions = read_text(folder, "versions.txt")
        config_text = read_text(folder, "config.yaml")
        self.config_present = config_text is not None
        self.config = flatten_yaml(config_text) if config_text else {}
        # group -> metric -> {(seed, episode): value}; group = (phase, method, scale, variant)
        self.values = defaultdict(lambda: defaultdict(dict))
        self.run_ids = set()
        self.duplicates = 0
        if self.metrics.status == "ok":
            self._index_metrics()
            if not self.values:
                self.metrics.unusable(0, "no usable rows")
        self.curves = defaultdict(dict)  # (method, scale, variant, unit) -> tag -> {step: v}
        if self.curves_table.status == "ok":
            self._index_curves()
        self._summaries = {}

    def _index_metrics(self):
        seen = {}
        for r in self.metrics.rows:
            method = norm_method(r["method"])
            variant = r["variant"] or "default"
            key = (r["unit"], r["phase"], r["seed"], r["episode"], r["metric"])
            if key in seen:
                line, value = seen[key]
                if value == r["value"] or (math.isnan(value) and math.isnan(r["value"])):
                    self.duplicates += 1
                else:
                    self.metrics.problem(r["_line"], f"repeats line {line} (unit {r['unit']}, "
                                                     f"{r['phase']} episode {r['episode']}, "
                                                     f"{r['metric']}) with another value "
                                                     f"({r['value']} vs {value}); ignored")
                continue
            seen[key] = (r["_line"], r["value"])
            self.run_ids.add(r["run_id"])
            group = (r["phase"], method, r["scale"], variant)
            self.values[group][r["metric"]][(r["unit"], r["seed"], r["episode"])] = r["value"]
        self.metrics.rows = []  # indexed; free the memory

    def _index_curves(self):
        seen = {}
        for r in self.curves_table.rows:
            key = (r["unit"], r["tag"], r["step"])
            if key in seen:
                if seen[key][1] != r["value"]:
                    self.curves_table.problem(r["_line"], f"repeats line {seen[key][0]} (unit "
                                                          f"{r['unit']}, step {r['step']}, "
                                                          f"{r['tag']}) with another value; "
                                                          "ignored")
                continue
            seen[key] = (r["_line"], r["value"])
            g = (norm_method(r["method"]), r["scale"], r["variant"] or "default", r["unit"])
            self.curves[g].setdefault(r["tag"], {})[r["step"]] = r["value"]
        self.curves_table.rows = []

    # -- queries --------------------------------------------------------------------------
    def series(self, method, scale, metric, variant="default", phase="eval"):
        """{(unit, seed, episode): value} or {}."""
        g = self.values.get((phase, method, scale, variant))
        if not g:
            return {}
        return g.get(metric, {})

    def cell(self, method, scale, metric, variant="default", phase="eval"):
        """fmt_ci of the summary; 'not run' without the group, 'no data' without the metric."""
        if (phase, method, scale, variant) not in self.values:
            return "not run"
        s = self.summary(method, scale, metric, variant, phase)
        return fmt_ci(s) if s else "no data"

    def summary(self, method, scale, metric, variant="default", phase="eval"):
        key = (method, scale, metric, variant, phase)
        if key not in self._summaries:
            vals = list(self.series(method, scale, metric, variant, phase).values())
            self._summaries[key] = Summary(vals) if vals else None
        return self._summaries[key]

    def groups(self, phase="eval"):
        return [g[1:] for g in self.values if g[0] == phase]

    def methods(self, phase="eval", variant="default"):
        found = {m for (m, s, v) in self.groups(phase) if v == variant}
        return sorted(found, key=method_sort_key)

    def scales(self, phase=None):
        found = set()
        for (ph, m, s, v) in self.values:
            if phase is None or ph == phase:
                found.add(s)
        return sorted(found)

    def metrics_present(self, phase="eval"):
        found = set()
        for g, d in self.values.items():
            if g[0] == phase:
                found.update(d.keys())
        order = {m: i for i, m in enumerate(METRIC_ORDER)}
        return sorted(found, key=lambda m: (order.get(m, len(order)), m))

    def variants(self, method, scale=None, phase="eval"):
        return sorted({v for (ph, m, s, v) in self.values
                       if ph == phase and m == method and (scale is None or s == scale)},
                      key=variant_sort_key)

    def config_value(self, key, default):
        v = self.config.get(key)
        if v is None:
            return default
        try:
            return float(v)
        except ValueError:
            return v

    def reward_curve(self, method, scale, variant="default"):
        """List of per-unit curves {step: reward}: training_curves.csv's average_reward, or
        metrics.csv's train phase for units without one."""
        out = []
        units_with_curve = set()
        for (m, s, v, unit), tags in sorted(self.curves.items()):
            if m == method and s == scale and v == variant and "average_reward" in tags:
                out.append(dict(tags["average_reward"]))
                units_with_curve.add(unit)
        by_unit = defaultdict(dict)
        for (unit, seed, ep), val in self.series(method, scale, "average_reward", variant,
                                                 "train").items():
            if unit not in units_with_curve:
                by_unit[unit][ep] = val
        out.extend(by_unit[u] for u in sorted(by_unit))
        return out

    def curve_tag_last(self, method, scale, tag, variant="default"):
        vals = []
        for (m, s, v, unit), tags in self.curves.items():
            if m == method and s == scale and v == variant and tag in tags and tags[tag]:
                vals.append(tags[tag][max(tags[tag])])
        return vals


def variant_sort_key(v):
    """'default' first, then natural order: T0=5 before T0=20."""
    parts = re.split(r"(\d+(?:\.\d+)?)", v)
    return (v != "default", [(0, float(p), "") if re.fullmatch(r"\d+(?:\.\d+)?", p) else
                             (1, 0.0, p) for p in parts if p])


def method_sort_key(m):
    return (KNOWN_METHODS.index(m) if m in KNOWN_METHODS else len(KNOWN_METHODS), m)


# ----------------------------------------------------------------------------------------------
# Comparisons and verdicts

HOLDS, MEANS, TIE, REV_MEANS, REV, NOT_RUN, APPROX = (
    "holds", "means", "tie", "rev-means", "rev", "not-run", "approx")
STATUS_TEXT = {HOLDS: "holds (CIs separate)",
               MEANS: "holds in the means only (CIs overlap or n < 2)",
               TIE: "tie (equal means)",
               REV_MEANS: "reversed in the means only (CIs overlap or n < 2)",
               REV: "reversed (CIs separate)", NOT_RUN: "not run",
               APPROX: "holds as ≈ (CIs overlap or n < 2)"}
STATUS_MARK = {HOLDS: "✓", MEANS: "✓ means only", TIE: "= tie", REV_MEANS: "✗ means only",
               REV: "✗ reversed", NOT_RUN: "not run", APPROX: "≈ (overlap)"}


def compare(a, b, higher_better):
    """Is a better than b? a, b: Summary or None."""
    if a is None or b is None or a.n == 0 or b.n == 0:
        return NOT_RUN
    d = (a.mean - b.mean) if higher_better else (b.mean - a.mean)
    separate = a.has_ci and b.has_ci and (a.lo > b.hi or b.lo > a.hi)
    if d > 0:
        return HOLDS if separate else MEANS
    if d == 0:
        return TIE
    return REV if separate else REV_MEANS


def compare_approx(a, b, higher_better):
    """a >~ b: a better, or the two indistinguishable (overlapping CIs)."""
    st = compare(a, b, higher_better)
    if st in (MEANS, TIE, REV_MEANS):
        return APPROX
    return st


REPRODUCED, NOT_REPRODUCED, PARTLY, NOTRUN = ("REPRODUCED", "NOT REPRODUCED", "PARTLY",
                                              "NOT RUN")


def verdict_of(statuses):
    """REPRODUCED: every part holds cleanly (CIs separate, or ≈ where ≈ is claimed);
    NOT REPRODUCED: some part is reversed with separate CIs; PARTLY: otherwise; NOT RUN: nothing
    could be checked. Parts not run are left out (and listed in the line)."""
    run = [s for s in statuses if s != NOT_RUN]
    if not run:
        return NOTRUN
    if any(s == REV for s in run):
        return NOT_REPRODUCED
    if all(s in (HOLDS, APPROX) for s in run):
        return REPRODUCED
    return PARTLY


def combine(verdicts):
    v = [x for x in verdicts if x != NOTRUN]
    if not v:
        return NOTRUN
    if all(x == REPRODUCED for x in v):
        return REPRODUCED
    if all(x == NOT_REPRODUCED for x in v):
        return NOT_REPRODUCED
    return PARTLY


class Claims:
    def __init__(self):
        self.lines = []  # (verdict, id, text)

    def add(self, verdict, cid, text):
        self.lines.append((verdict, cid, text))

    def markdown(self):
        return [f"- **{v}** `{cid}` — {text}" for v, cid, text in self.lines]


def s_text(method, s):
    return f"{name_of(method)} {fmt_ci(s)}" if s and s.n else f"{name_of(method)} not run"


def ordering_pairs():
    """All pairs (better, worse) implied by the chain, with whether the relation is >~."""
    pairs = []
    for i in range(len(PAPER_ORDER)):
        for j in range(i + 1, len(PAPER_ORDER)):
            a, b = PAPER_ORDER[i], PAPER_ORDER[j]
            pairs.append((a, b, (a, b) == ("sac", "couav-pro")))
    return pairs


def pair_label(a, b, approx):
    return f"{name_of(a)} {'≳' if approx else '>'} {name_of(b)}"


# ----------------------------------------------------------------------------------------------
# Figures

def moving_average(y, w):
    if w <= 1 or len(y) < 2:
        return np.asarray(y, dtype=float)
    y = np.asarray(y, dtype=float)
    c = np.cumsum(np.insert(y, 0, 0.0))
    out = np.empty_like(y)
    for i in range(len(y)):
        lo = max(0, i - w + 1)
        out[i] = (c[i + 1] - c[lo]) / (i + 1 - lo)
    return out


def smoothing_window(n):
    return max(1, min(50, int(round(n / 20.0))))


def mean_curve(curves):
    """Per-step mean over units (steps any unit has)."""
    steps = sorted({s for c in curves for s in c})
    ys = []
    for s in steps:
        v = [c[s] for c in curves if s in c and math.isfinite(c[s])]
        ys.append(sum(v) / len(v) if v else math.nan)
    return steps, ys


def figure_convergence(data, path):
    scales = data.scales() or PAPER_SCALES
    fig, axes = plt.subplots(1, len(scales), figsize=(5.2 * len(scales), 4.0), squeeze=False)
    drawn = False
    for ax, scale in zip(axes[0], scales):
        missing = []
        for m in DRL_METHODS:
            curves = data.reward_curve(m, scale)
            if not curves:
                missing.append(name_of(m))
                continue
            for c in curves:
                st = sorted(c)
                ax.plot(st, [c[s] for s in st], color=COLOURS[m], alpha=0.18, linewidth=0.7)
            steps, ys = mean_curve(curves)
            w = smoothing_window(len(steps))
            ax.plot(steps, moving_average(ys, w), color=COLOURS[m], linewidth=1.8,
                    label=f"{name_of(m)} (MA {w})")
            drawn = True
        ax.set_title(f"|Tk| = {scale}")
        ax.set_xlabel("training episode")
        ax.set_ylabel("average reward")
        ax.grid(alpha=0.3)
        if missing:
            ax.text(0.02, 0.02, "not run: " + ", ".join(missing), transform=ax.transAxes,
                    fontsize=8, color="dimgray")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="lower right")
    fig.suptitle("Convergence of the DRL methods (raw: faint; moving average: solid)")
    save_figure(fig, path)
    return drawn


def grouped_bars(ax, data, methods, scales, metric, variant="default"):
    width = 0.8 / max(1, len(methods))
    x = np.arange(len(scales))
    for i, m in enumerate(methods):
        for j, scale in enumerate(scales):
            s = data.summary(m, scale, metric, variant)
            pos = x[j] - 0.4 + width * (i + 0.5)
            if s is None or s.n == 0:
                ax.text(pos, 0, "n/r", rotation=90, fontsize=6, ha="center", va="bottom",
                        color="dimgray")
                continue
            err = s.half if s.has_ci else 0.0
            ax.bar(pos, s.mean, width, yerr=err, color=COLOURS.get(m, "tab:cyan"),
                   capsize=2, error_kw={"linewidth": 0.8})
    ax.set_xticks(x)
    ax.set_xticklabels([f"|Tk|={s}" for s in scales])
    ax.grid(axis="y", alpha=0.3)


def legend_handles(methods):
    from matplotlib.patches import Patch
    return [Patch(color=COLOURS.get(m, "tab:cyan"), label=name_of(m)) for m in methods]


def figure_overall(data, path):
    scales = data.scales("eval")
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    for ax, (metric, label, hb) in zip(axes.flat, CRITERIA):
        grouped_bars(ax, data, PAPER_METHODS, scales, metric)
        ax.set_title(label + ("" if hb else " (lower is better)"), fontsize=10)
    fig.legend(handles=legend_handles(PAPER_METHODS), loc="upper center", ncol=6,
               bbox_to_anchor=(0.5, 1.02))
    fig.suptitle("Overall performance, evaluation episodes (bars: mean; whiskers: 95 % CI; "
                 "n/r: not run)", y=1.05)
    fig.tight_layout()
    save_figure(fig, path)


def reference_variant(data, method, scale):
    """The variant that stands for MASAC (no link) or SAC (every step) beside the CoUAV-Pro
    sweep: the default one, else the method's only (first) variant at that scale (the
    latency-sweep preset names them no-link and profile=geo;every-step)."""
    found = data.variants(method, scale)
    if "default" in found or not found:
        return "default"
    return sorted(found)[0]


def figure_communication(data, path):
    present = [m for m, _ in COMM_METRICS if m in data.metrics_present()]
    if not present:
        return False
    methods = [m for m in data.methods() if m in KNOWN_METHODS] + \
        [m for m in data.methods() if m not in KNOWN_METHODS]
    if not methods:  # no unit of the default variant (a sweep): the trade-off figure has it
        return False
    scales = data.scales("eval")
    fig, axes = plt.subplots(2, 2, figsize=(13, 8))
    for ax, (metric, label) in zip(axes.flat, COMM_METRICS):
        if metric not in present:
            ax.text(0.5, 0.5, f"{metric}: not in metrics.csv", ha="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        grouped_bars(ax, data, methods, scales, metric)
        ax.set_title(label, fontsize=10)
        sums = [data.summary(m, sc, metric) for m in methods for sc in scales]
        if all(x is None or x.mean == 0 for x in sums):
            ax.text(0.5, 0.6, "all 0", ha="center", transform=ax.transAxes, color="dimgray")
    fig.legend(handles=legend_handles(methods), loc="upper center", ncol=len(methods),
               bbox_to_anchor=(0.5, 1.02))
    fig.suptitle("Communication per round, evaluation episodes, default variants", y=1.05)
    fig.tight_layout()
    save_figure(fig, path)
    return True


def link_settings(data, variant):
    """(profile, loss, T0) of a CoUAV-Pro variant, with the config's defaults for what it omits."""
    v = parse_variant(variant)
    t0_default = data.config_value("sharing.sync_interval_steps", 10.0)
    profile_default = data.config_value("satellite.profile", "ideal")
    t0 = v.get("t0", v.get("sync_interval_steps", t0_default))
    loss = v.get("loss", 0.0)
    loss = float(loss) if isinstance(loss, (int, float)) else math.nan  # unparsable: nan
    t0 = float(t0) if isinstance(t0, (int, float)) else math.nan
    return str(v.get("profile", profile_default)), loss, t0


def tradeoff_sets(data):
    """scale -> {(profile, loss): [(T0, variant)]} for CoUAV-Pro, only where T0 varies."""
    out = {}
    for scale in data.scales("eval"):
        lines = defaultdict(list)
        for v in data.variants("couav-pro", scale):
            profile, loss, t0 = link_settings(data, v)
            if math.isfinite(t0) and not math.isnan(loss):
                lines[(profile, loss)].append((t0, v))
        lines = {k: sorted(vs) for k, vs in lines.items() if len({t for t, _ in vs}) >= 2}
        if lines:
            out[scale] = lines
    return out


def link_x_metric(data, points):
    """satellite_cost if any plotted point has a non-zero cost, else satellite_bytes."""
    for (m, scale, v) in points:
        s = data.summary(m, scale, "satellite_cost", v)
        if s and s.n and s.mean != 0:
            return "satellite_cost", "satellite cost per round (cost units)"
    return "satellite_bytes", "satellite bytes per round"


def figure_link_tradeoff(data, path):
    sets = tradeoff_sets(data)
    if not sets:
        return None
    scales = sorted(sets)
    points = [("couav-pro", sc, v) for sc in scales for vs in sets[sc].values() for _, v in vs]
    points += [(m, sc, "default") for sc in scales for m in ("masac", "sac")]
    xm, xlabel = link_x_metric(data, points)
    ys = [("average_reward", "average reward"), ("collection_rate", "collection rate"),
          ("duplicate_visits", "duplicate visits")]
    fig, axes = plt.subplots(len(ys), len(scales), figsize=(6 * len(scales), 3.3 * len(ys)),
                             squeeze=False)
    for col, scale in enumerate(scales):
        for row, (ym, ylab) in enumerate(ys):
            ax = axes[row][col]
            for k, ((profile, loss), vs) in enumerate(sorted(sets[scale].items())):
                xs, yv, er, labels = [], [], [], []
                for t0, v in vs:
                    sx, sy = data.summary("couav-pro", scale, xm, v), \
                        data.summary("couav-pro", scale, ym, v)
                    if not sx or not sy:
                        continue
                    xs.append(sx.mean)
                    yv.append(sy.mean)
                    er.append(sy.half if sy.has_ci else 0.0)
                    labels.append(f"T0={t0:g}")
                if not xs:
                    continue
                ax.errorbar(xs, yv, yerr=er, marker="o", capsize=2, linewidth=1,
                            label=f"CoUAV-Pro {profile}, loss {loss:g}")
                for x, y, lab in zip(xs, yv, labels):
                    ax.annotate(lab, (x, y), fontsize=6, xytext=(2, 2),
                                textcoords="offset points")
            for m, marker, lab in (("masac", "s", "MASAC (no link)"),
                                   ("sac", "^", "SAC (global, every step)")):
                ref = reference_variant(data, m, scale)
                sx, sy = data.summary(m, scale, xm, ref), data.summary(m, scale, ym, ref)
                if sy and sy.n:
                    x = sx.mean if sx and sx.n else 0.0
                    ax.errorbar([x], [sy.mean], yerr=[sy.half if sy.has_ci else 0.0],
                                marker=marker, color=COLOURS[m], capsize=2, linestyle="none",
                                markersize=8, label=lab)
            ax.set_xscale("symlog", linthresh=1e-3 if xm == "satellite_cost" else 1.0)
            ax.margins(x=0.12)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylab)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(f"|Tk| = {scale}")
                ax.legend(fontsize=7)
    fig.suptitle("Performance vs link use: CoUAV-Pro at each T0 (mean, 95 % CI)")
    fig.tight_layout()
    save_figure(fig, path)
    return {"scales": scales, "sets": sets, "x": xm}


def degradation_sets(data):
    """scale -> T0 -> {(profile, loss): variant}, for CoUAV-Pro variants naming a profile or a
    loss, plus the default variant as the ideal baseline."""
    out = {}
    for scale in data.scales("eval"):
        variants = data.variants("couav-pro", scale)
        named = [v for v in variants if {"profile", "loss"} & set(parse_variant(v))]
        if not named:
            continue
        by_t0 = defaultdict(dict)
        for v in named + (["default"] if "default" in variants else []):
            profile, loss, t0 = link_settings(data, v)
            if math.isnan(t0) or math.isnan(loss):
                continue  # a variant this script cannot place (reported in the Variants table)
            by_t0[t0].setdefault((profile, loss), v)
        if not by_t0:
            continue
        out[scale] = dict(by_t0)
    return out


PROFILE_ORDER = ["ideal", "leo", "meo", "geo"]


def figure_link_degradation(data, path):
    sets = degradation_sets(data)
    if not sets:
        return None
    t0_default = data.config_value("sharing.sync_interval_steps", 10.0)
    chosen = {}
    for scale, by_t0 in sets.items():
        t0 = t0_default if t0_default in by_t0 else max(by_t0, key=lambda t: len(by_t0[t]))
        chosen[scale] = (t0, by_t0[t0])
    scales = sorted(chosen)
    metrics = [("average_reward", "average reward"), ("collection_rate", "collection rate"),
               ("duplicate_visits", "duplicate visits"), ("satellite_lost", "satellite msgs lost")]
    fig, axes = plt.subplots(len(scales), len(metrics), figsize=(4.4 * len(metrics),
                                                                 3.6 * len(scales)),
                             squeeze=False)
    for row, scale in enumerate(scales):
        t0, cells = chosen[scale]
        profiles = sorted({p for p, _ in cells},
                          key=lambda p: (PROFILE_ORDER.index(p) if p in PROFILE_ORDER else 9, p))
        losses = sorted({lo for _, lo in cells})
        width = 0.8 / max(1, len(losses))
        for col, (metric, label) in enumerate(metrics):
            ax = axes[row][col]
            if metric not in data.metrics_present():
                ax.text(0.5, 0.5, f"{metric}: not in metrics.csv", ha="center",
                        transform=ax.transAxes, fontsize=8)
                ax.set_axis_off()
                continue
            labelled = set()
            for i, loss in enumerate(losses):
                for j, p in enumerate(profiles):
                    v = cells.get((p, loss))
                    s = data.summary("couav-pro", scale, metric, v) if v else None
                    pos = j - 0.4 + width * (i + 0.5)
                    if s is None or s.n == 0:
                        continue
                    ax.bar(pos, s.mean, width, yerr=s.half if s.has_ci else 0.0, capsize=2,
                           color=plt.cm.viridis(i / max(1, len(losses) - 1) * 0.85),
                           label=None if loss in labelled else f"loss {loss:g}")
                    labelled.add(loss)
            ax.set_xticks(range(len(profiles)))
            ax.set_xticklabels(profiles)
            ax.set_title(f"{label}, |Tk|={scale}, T0={t0:g}", fontsize=9)
            ax.grid(axis="y", alpha=0.3)
            if col == 0:
                ax.legend(fontsize=7)
    fig.suptitle("CoUAV-Pro under each link profile and loss rate (mean, 95 % CI)")
    fig.tight_layout()
    save_figure(fig, path)
    return chosen


# ----------------------------------------------------------------------------------------------
# Report sections

def final_window(curve):
    """Rewards of the last max(10, 10 %) training episodes of one curve."""
    steps = sorted(curve)
    w = min(len(steps), max(10, int(math.ceil(0.1 * len(steps)))))
    return [curve[s] for s in steps[-w:]], w


def final_training_summary(data, method, scale):
    vals, windows, lengths = [], [], []
    for c in data.reward_curve(method, scale):
        if not c:
            continue
        v, w = final_window(c)
        vals.extend(v)
        windows.append(w)
        lengths.append(max(c) + 1)
    if not vals:
        return None, [], []
    return Summary(vals), windows, lengths


def plateau_episode(curve):
    """First episode at which the moving average has covered 95 % of its rise from the first
    window to the final window (the 'reaches stability' point), or None."""
    steps = sorted(curve)
    if len(steps) < 4:
        return None
    y = [curve[s] for s in steps]
    w = smoothing_window(len(y))
    ma = moving_average(y, w)
    final = sum(final_window(curve)[0]) / final_window(curve)[1]
    start = ma[min(len(ma) - 1, w - 1)]
    rise = final - start
    if rise == 0:
        return steps[0]
    for s, v in zip(steps, ma):
        if (v - start) / rise >= 0.95:
            return s
    return steps[-1]


def build_claims(data, claims, notes):
    scales = data.scales("eval")
    reasons = set()

    # 1. The ordering on the six criteria, per criterion and scale.
    pair_tables = {}
    per_criterion = {}
    for metric, label, hb in CRITERIA:
        scale_verdicts = []
        pair_tables[metric] = {}
        for scale in scales:
            statuses = []
            groups = defaultdict(list)
            for a, b, approx in ordering_pairs():
                sa, sb = data.summary(a, scale, metric), data.summary(b, scale, metric)
                st = (compare_approx if approx else compare)(sa, sb, hb)
                statuses.append(st)
                groups[st].append(pair_label(a, b, approx))
                pair_tables[metric][(a, b, scale)] = st
            v = verdict_of(statuses)
            if all(data.summary(m, scale, metric) is None for m in PAPER_ORDER):
                v = NOTRUN
            scale_verdicts.append(v)
            chain = " · ".join(s_text(m, data.summary(m, scale, metric)) for m in PAPER_ORDER)
            parts = []
            for st in (HOLDS, APPROX, MEANS, TIE, REV_MEANS, REV, NOT_RUN):
                if groups[st]:
                    parts.append(f"{STATUS_TEXT[st]}: {', '.join(groups[st])}")
            direction = "higher is better" if hb else "lower is better"
            ns = sorted({data.summary(m, scale, metric).n for m in PAPER_ORDER
                         if data.summary(m, scale, metric)})
            claims.add(v, f"ordering/{metric}/{scale}",
                       f"SAC ≳ CoUAV-Pro > MASAC > DQN > GA > RND on {CLAIM_LABEL[metric]} "
                       f"({direction}) at |Tk| = {scale}: {chain} (n = "
                       f"{', '.join(map(str, ns)) or '0'} eval episodes). " + "; ".join(parts) +
                       ".")
            if v in (NOT_REPRODUCED, PARTLY):
                reasons.add("ordering")
        per_criterion[metric] = combine(scale_verdicts)
    for metric, label, hb in CRITERIA:
        claims.add(per_criterion[metric], f"ordering/{metric}",
                   f"the ordering on {CLAIM_LABEL[metric]}, over the scales run "
                   f"({', '.join(map(str, scales)) or 'none'}).")
    claims.add(combine(per_criterion.values()), "ordering",
               "the ordering on all six criteria at all scales run (paper: 'outperforming DQN, "
               "MASAC, GA and RND in terms of all six criteria').")
    missing_scales = [s for s in PAPER_SCALES if s not in scales]
    if missing_scales:
        notes.append(f"Scales not run: {', '.join(map(str, missing_scales))}.")

    # 2. CoUAV-Pro approaches SAC (criterion by criterion).
    for metric, label, hb in CRITERIA:
        statuses, parts = [], []
        for scale in scales:
            a, b = data.summary("couav-pro", scale, metric), data.summary("sac", scale, metric)
            if not a or not b:
                statuses.append(NOT_RUN)
                parts.append(f"|Tk|={scale}: not run")
                continue
            gap = (b.mean - a.mean) / abs(b.mean) if b.mean else math.nan
            if not hb:
                gap = -gap
            overlap = a.has_ci and b.has_ci and not (a.lo > b.hi or b.lo > a.hi)
            close = (math.isfinite(gap) and abs(gap) <= APPROACH_TOLERANCE) or overlap
            statuses.append(HOLDS if close else REV)
            parts.append(f"|Tk|={scale}: CoUAV-Pro {fmt_ci(a)} vs SAC {fmt_ci(b)}, "
                         f"{'behind' if gap > 0 else 'ahead'} by {abs(gap) * 100:.1f} %"
                         f"{', CIs overlap' if overlap else ''}")
        v = verdict_of(statuses)
        claims.add(v, f"approaches-sac/{metric}",
                   f"CoUAV-Pro approaches SAC on {CLAIM_LABEL[metric]} (within "
                   f"{APPROACH_TOLERANCE * 100:.0f} % of SAC's mean or overlapping CIs): "
                   + "; ".join(parts) + ".")
        if v != REPRODUCED and v != NOTRUN:
            reasons.add("approach")

    # 3. |Tk| = 170 rewards as ratios to SAC, training (the paper's number) and evaluation.
    for source in ("train", "eval"):
        if source == "train":
            summ = {m: final_training_summary(data, m, 170)[0] for m in DRL_METHODS}
            what = ("final training window (last max(10, 10 %) episodes of the training curve; "
                    "successive episodes are autocorrelated, so this CI is optimistic)")
        else:
            summ = {m: data.summary(m, 170, "average_reward") for m in DRL_METHODS}
            what = "evaluation episodes"
        if not summ["sac"] or summ["sac"].n == 0:
            claims.add(NOTRUN, f"ratio170/{source}",
                       f"|Tk| = 170 average rewards relative to SAC ({what}): SAC not run at "
                       "170.")
            continue
        if summ["sac"].mean <= 0:
            claims.add(NOT_REPRODUCED, f"ratio170/{source}",
                       f"|Tk| = 170 average rewards relative to SAC ({what}): SAC's mean reward "
                       f"{fmt_ci(summ['sac'])} is not positive, so the ratios cannot be compared.")
            continue
        statuses, parts, ratios = [], [], {}
        for m in ("couav-pro", "masac", "dqn"):
            paper = PAPER_REWARD_170[m] / PAPER_REWARD_170["sac"]
            s = summ[m]
            if not s or s.n == 0:
                statuses.append(NOT_RUN)
                parts.append(f"{name_of(m)}: not run (paper {paper:.3f})")
                continue
            r, h = ratio_ci(s, summ["sac"])
            ratios[m] = r
            inside = math.isfinite(h) and abs(r - paper) <= h
            statuses.append(HOLDS if inside else MEANS)
            ci = f"{r:.3f} ± {h:.3f}" if math.isfinite(h) else f"{r:.3f} (no CI)"
            parts.append(f"{name_of(m)} {fmt_ci(s)} → ratio {ci} vs paper {paper:.3f} "
                         f"({PAPER_REWARD_170[m]:.2f}/{PAPER_REWARD_170['sac']:.2f}), "
                         f"{'inside' if inside else 'outside'} our CI")
        v = verdict_of(statuses)
        if v == PARTLY:
            # Qualitative pattern: CoUAV-Pro closest to SAC, then MASAC, then DQN, all below SAC.
            rs = [ratios.get(m) for m in ("couav-pro", "masac", "dqn")]
            known = [r for r in rs if r is not None]
            pattern = (len(known) >= 2 and all(x > y for x, y in zip(known, known[1:]))
                       and all(r < 1.0 for r in known))
            if not pattern:
                v = NOT_REPRODUCED
        claims.add(v, f"ratio170/{source}",
                   f"|Tk| = 170 average reward relative to SAC ({what}); SAC {fmt_ci(summ['sac'])}"
                   f" (paper 2.11): " + "; ".join(parts) + ". REPRODUCED = every paper ratio "
                   "inside our 95 % CI of the ratio (delta method); PARTLY = outside, but the "
                   "pattern CoUAV-Pro > MASAC > DQN, all below SAC, holds in the means.")
        if v != REPRODUCED and v != NOTRUN:
            reasons.add("ratio")

    # 4. Reward and collection rate fall as |Tk| grows.
    for metric, who, cid in (("average_reward", DRL_METHODS, "reward-falls-with-scale"),
                             ("collection_rate", PAPER_METHODS, "collection-falls-with-scale")):
        statuses, parts = [], []
        for m in who:
            seq = [(sc, data.summary(m, sc, metric)) for sc in scales]
            seq = [(sc, s) for sc, s in seq if s]
            if len(seq) < 2:
                statuses.append(NOT_RUN)
                parts.append(f"{name_of(m)}: fewer than two scales run")
                continue
            sts = [compare(s1, s2, True) for (_, s1), (_, s2) in zip(seq, seq[1:])]
            statuses.extend(sts)
            parts.append(f"{name_of(m)} " + " → ".join(f"{sc}: {fmt_ci(s)}" for sc, s in seq) +
                         f" ({', '.join(STATUS_MARK[x] for x in sts)})")
        label = "average reward of every DRL method" if metric == "average_reward" else \
            "task collection rate of every method"
        claims.add(verdict_of(statuses), cid,
                   f"the {label} decreases as |Tk| grows (eval): " + "; ".join(parts) + ".")

    # 5. SAC has the highest collection rate; MASAC and DQN collect about 60 %, MASAC > DQN.
    statuses, parts = [], []
    for scale in scales:
        sac = data.summary("sac", scale, "collection_rate")
        sts = [compare(sac, data.summary(m, scale, "collection_rate"), True)
               for m in PAPER_METHODS if m != "sac"]
        statuses.extend(sts)
        worst = [name_of(m) for m, st in zip([x for x in PAPER_METHODS if x != "sac"], sts)
                 if st in (REV, REV_MEANS, TIE)]
        parts.append(f"|Tk|={scale}: SAC {fmt_ci(sac)}" +
                     (f", not above {', '.join(worst)}" if worst else ""))
    claims.add(verdict_of(statuses), "sac-highest-collection",
               "SAC has the highest task collection rate: " + "; ".join(parts) + ".")
    statuses, parts = [], []
    for scale in scales:
        band = []
        for m in ("masac", "dqn"):
            s = data.summary(m, scale, "collection_rate")
            if not s:
                statuses.append(NOT_RUN)
                continue
            lo, hi = AROUND_60_BAND
            if lo <= s.mean <= hi:
                st = HOLDS
            elif s.hi >= lo and s.lo <= hi:
                st = REV_MEANS
            else:
                st = REV
            statuses.append(st)
            band.append(f"{name_of(m)} {'inside' if st == HOLDS else 'outside'} 50–70 %")
        st = compare(data.summary("masac", scale, "collection_rate"),
                     data.summary("dqn", scale, "collection_rate"), True)
        statuses.append(st)
        masac = fmt_ci(data.summary("masac", scale, "collection_rate"))
        parts.append(f"|Tk|={scale}: MASAC {masac}"
                     f", DQN {fmt_ci(data.summary('dqn', scale, 'collection_rate'))} ("
                     f"{', '.join(band)}), MASAC > DQN {STATUS_TEXT[st]}")
    claims.add(verdict_of(statuses), "masac-dqn-around-60",
               "MASAC and DQN collect 'around 60 %' (read as 50–70 %), MASAC above DQN: " +
               "; ".join(parts) + ".")

    # 6. Processing time: CoUAV-Pro and SAC slightly longer than MASAC and DQN; GA shorter.
    statuses, parts = [], []
    for scale in scales:
        sts = []
        for a, b in (("couav-pro", "masac"), ("couav-pro", "dqn"), ("sac", "masac"),
                     ("sac", "dqn"), ("couav-pro", "ga"), ("sac", "ga")):
            st = compare(data.summary(a, scale, "processing_time_s"),
                         data.summary(b, scale, "processing_time_s"), True)
            sts.append(f"{name_of(a)} longer than {name_of(b)}: {STATUS_MARK[st]}")
            statuses.append(st)
        parts.append(f"|Tk|={scale}: " + ", ".join(sts))
    claims.add(verdict_of(statuses), "processing-time-text",
               "the paper's text on Fig. (delay): CoUAV-Pro and SAC take slightly longer than the "
               "other RL methods, GA returns sooner (this contradicts 'lower is better' in the "
               "ordering claim; see Ambiguities): " + "; ".join(parts) + ".")

    # 7. Energy: SAC lowest, CoUAV-Pro next, GA and RND above every DRL method.
    statuses, parts = [], []
    for scale in scales:
        e = {m: data.summary(m, scale, "energy_per_uav_j") for m in PAPER_METHODS}
        sts = [compare(e["sac"], e[m], False) for m in PAPER_METHODS if m != "sac"]
        sts += [compare(e["couav-pro"], e[m], False) for m in ("masac", "dqn", "ga", "rnd")]
        sts += [compare(e[d], e[h], False) for h in ("ga", "rnd") for d in DRL_METHODS]
        statuses.extend(sts)
        drl = [e[m].mean for m in DRL_METHODS if e[m]]
        spread = (max(drl) - min(drl)) / (sum(drl) / len(drl)) if len(drl) >= 2 and sum(drl) \
            else math.nan
        parts.append(f"|Tk|={scale}: " + ", ".join(s_text(m, e[m]) for m in PAPER_METHODS) +
                     f"; spread among the DRL methods {spread * 100:.1f} % of their mean"
                     f"; {sum(x == HOLDS for x in sts)} of {len(sts)} pairs hold with separate "
                     f"CIs, {sum(x == REV for x in sts)} reversed")
    claims.add(verdict_of(statuses), "energy-text",
               "the paper's text on Fig. (energy): SAC lowest, closely followed by CoUAV-Pro; GA "
               "and RND higher than the RL methods ('minimal variation' among the RL methods is "
               "shown as the spread, not judged): " + "; ".join(parts) + ".")

    # 8. DQN 'quickly reaches stability'.
    statuses, parts = [], []
    for scale in data.scales():
        eps = {}
        for m in DRL_METHODS:
            curves = data.reward_curve(m, scale)
            if curves:
                steps, ys = mean_curve(curves)
                eps[m] = plateau_episode(dict(zip(steps, ys)))
        eps = {m: e for m, e in eps.items() if e is not None}
        if "dqn" not in eps or len(eps) < 2:
            statuses.append(NOT_RUN)
            continue
        first = min(eps.values())
        statuses.append(MEANS if eps["dqn"] == first else REV_MEANS)
        parts.append(f"|Tk|={scale}: " + ", ".join(f"{name_of(m)} {e}" for m, e in eps.items()))
    v = verdict_of(statuses)
    claims.add(v, "dqn-stabilises-first",
               "DQN 'quickly reaches stability': training episode at which the smoothed reward "
               "has covered 95 % of its rise to the final window: " + ("; ".join(parts) or
                                                                        "no training curves") +
               ". One curve per method, no CI: at best PARTLY (means only).")

    # 9. Duplicate visits: none for centralised methods; CoUAV-Pro fewer than MASAC.
    statuses, parts = [], []
    if "duplicate_visits" in data.metrics_present():
        for scale in scales:
            for m in CENTRAL_METHODS:
                vals = list(data.series(m, scale, "duplicate_visits").values())
                if not vals:
                    statuses.append(NOT_RUN)
                    continue
                statuses.append(HOLDS if max(vals) == 0 else REV)
                if max(vals) != 0:
                    parts.append(f"|Tk|={scale}: {name_of(m)} has duplicate visits "
                                 f"{fmt_ci(Summary(vals))}")
            st = compare(data.summary("couav-pro", scale, "duplicate_visits"),
                         data.summary("masac", scale, "duplicate_visits"), False)
            statuses.append(st)
            parts.append(f"|Tk|={scale}: CoUAV-Pro "
                         f"{fmt_ci(data.summary('couav-pro', scale, 'duplicate_visits'))} vs MASAC "
                         f"{fmt_ci(data.summary('masac', scale, 'duplicate_visits'))} "
                         f"({STATUS_TEXT[st]})")
    claims.add(verdict_of(statuses), "duplicates",
               "centralised methods never visit a task twice, and CoUAV-Pro's sharing avoids "
               "redundant assignments compared with MASAC (fewer duplicate visits): " +
               ("; ".join(parts) or "duplicate_visits not in metrics.csv") + ".")

    # 10. Less communication than the centralised SAC.
    statuses, parts = [], []
    if "satellite_messages" in data.metrics_present():
        for scale in scales:
            for metric in ("satellite_messages", "satellite_bytes"):
                a = data.summary("couav-pro", scale, metric)
                b = data.summary("sac", scale, metric)
                st = compare(a, b, False)
                statuses.append(st)
                parts.append(f"|Tk|={scale} {metric}: CoUAV-Pro {fmt_ci(a)} vs SAC {fmt_ci(b)}"
                             f" ({STATUS_TEXT[st]})")
    claims.add(verdict_of(statuses), "less-communication",
               "CoUAV-Pro 'significantly reduces the frequency of communication' compared with "
               "the centralised SAC (satellite messages and bytes per round): " +
               ("; ".join(parts) or "satellite metrics not in metrics.csv") + ".")

    # 11. §V-C: the expected decay gap E(ΔV) against the measured one.
    statuses, parts = [], []
    for scale in scales:
        for v in data.variants("couav-pro", scale):
            meas = data.series("couav-pro", scale, "decay_gap_measured", v)
            exp_ = data.series("couav-pro", scale, "decay_gap_expected", v)
            keys = sorted(set(meas) & set(exp_))
            if len(keys) < 2:
                continue
            d = Summary([meas[k] - exp_[k] for k in keys])
            # Equal to rounding (a zero-width interval around 1e-16) counts as agreement.
            inside = d.has_ci and d.lo - 1e-9 <= 0.0 <= d.hi + 1e-9
            statuses.append(REPRODUCED if inside else NOT_REPRODUCED)
            parts.append(f"|Tk|={scale} {v}: measured {fmt_ci(Summary([meas[k] for k in keys]))}"
                         f", expected {fmt_ci(Summary([exp_[k] for k in keys]))}, difference "
                         f"{fmt_ci(d)} ({'agrees' if inside else 'differs'})")
    claims.add(combine(statuses), "decay-gap",
               "§V-C's expected decay gap E(ΔV) predicts the measured one, per CoUAV-Pro variant "
               "(agrees where the 95 % CI of the per-round difference measured − expected "
               "contains 0; REPRODUCED if every variant agrees, PARTLY if some do): " +
               ("; ".join(parts) or "no CoUAV-Pro rounds with both values") + ".")

    return pair_tables, reasons


def section_pairs(data, pair_tables):
    out = ["### Pairwise orderings in detail", "",
           "✓ holds with separate 95 % CIs · ✓ means only: holds in the means, CIs overlap · "
           "≈: the ≳ relation with overlapping CIs · ✗ means only: reversed in the means, CIs "
           "overlap · ✗ reversed: reversed with separate CIs. Lower-is-better criteria are "
           "compared inverted (smaller = better).", ""]
    scales = data.scales("eval")
    for metric, label, hb in CRITERIA:
        out.append(f"**{label}** ({'higher' if hb else 'lower'} is better)")
        out.append("")
        rows = []
        for a, b, approx in ordering_pairs():
            rows.append([pair_label(a, b, approx)] +
                        [STATUS_MARK[pair_tables[metric][(a, b, sc)]] for sc in scales])
        out += md_table(["pair"] + [f"|Tk|={s}" for s in scales], rows)
        out.append("")
    return out


def metric_table(data, metric, methods, scales, variant="default", phase="eval"):
    ns = set()
    rows = []
    for m in methods:
        cells = []
        for sc in scales:
            s = data.summary(m, sc, metric, variant, phase)
            cells.append(data.cell(m, sc, metric, variant, phase))
            if s:
                ns.add(s.n)
        if any(c not in ("not run", "no data") for c in cells):
            rows.append([name_of(m)] + cells)
    return rows, ns


def section_results(data):
    out = ["## Results: evaluation episodes, mean ± 95 % CI", ""]
    scales = data.scales("eval")
    methods = data.methods("eval")
    missing = [m for m in PAPER_METHODS + [REFERENCE] if m not in methods]
    for m in missing:
        out.append(f"- {name_of(m)}: not run (no evaluation rows).")
    out += ([""] if missing else []) + [
            "Each cell is the mean over the evaluation episodes of the method's default variant "
            "± the half-width of the 95 % Student-t confidence interval, t(0.975, n−1)·s/√n; "
            "'not run' means no data. n is given per table.", ""]
    excluded = 0
    for metric in data.metrics_present("eval"):
        rows, ns = metric_table(data, metric, methods, scales)
        if not rows:
            continue
        for m in methods:
            for sc in scales:
                s = data.summary(m, sc, metric)
                if s:
                    excluded += s.excluded
        label = CRITERION_LABEL.get(metric, METRIC_LABEL.get(metric, metric))
        n_text = ", ".join(str(n) for n in sorted(ns))
        out.append(f"**{label}** (`{metric}`; n = {n_text} episodes per cell)")
        out.append("")
        out += md_table(["method"] + [f"|Tk|={s}" for s in scales], rows)
        out.append("")
    if excluded:
        out.append(f"{excluded} non-finite values (inf/nan) were left out of these statistics.")
        out.append("")
    # training: final window
    rows = []
    for m in DRL_METHODS:
        cells, any_ = [], False
        for sc in data.scales():
            s, windows, lengths = final_training_summary(data, m, sc)
            if s:
                any_ = True
                cells.append(f"{fmt_ci(s)} ({len(lengths)} run(s), {max(lengths)} episodes, "
                             f"last {max(windows)})")
            else:
                cells.append("not run")
        if any_:
            rows.append([name_of(m)] + cells)
    if rows:
        out += ["**Average reward at the end of training** (last max(10, 10 %) training "
                "episodes; consecutive episodes are autocorrelated, so the interval is "
                "optimistic)", ""]
        out += md_table(["method"] + [f"|Tk|={s}" for s in data.scales()], rows)
        out.append("")
    # variants
    variant_rows = []
    key_metrics = ["average_reward", "collection_rate", "completion_rate", "duplicate_visits",
                   "satellite_messages", "satellite_bytes", "satellite_cost", "satellite_lost"]
    key_metrics = [k for k in key_metrics if k in data.metrics_present("eval")]
    for (m, sc, v) in sorted(data.groups("eval"), key=lambda g: (method_sort_key(g[0]), g[1],
                                                                 variant_sort_key(g[2]))):
        if v == "default":
            continue
        variant_rows.append([name_of(m), sc, v] +
                            [data.cell(m, sc, k, v) for k in key_metrics])
    if variant_rows:
        out += ["**Variants** (evaluation episodes, mean ± 95 % CI)", ""]
        out += md_table(["method", "|Tk|", "variant"] + key_metrics, variant_rows)
        out.append("")
    return out


def section_run(data):
    out = ["## What was run", ""]
    if data.run_ids:
        out.append(f"Run id(s) in metrics.csv: {', '.join(sorted(data.run_ids))}.")
        out.append("")
    out.append("### Plan (plan.txt)")
    out.append("")
    if data.plan is None:
        out.append("plan.txt: not found.")
    else:
        lines = data.plan.rstrip("\n").splitlines()
        out.append("```")
        out += lines[:200]
        if len(lines) > 200:
            out.append(f"... ({len(lines) - 200} more lines in plan.txt)")
        out.append("```")
    out.append("")
    out.append("### Units and wall times (units.csv)")
    out.append("")
    u = data.units
    if u.status != "ok":
        out.append(f"units.csv: {u.status} ({u.reason}); wall times unknown.")
    else:
        rows, total = [], 0.0
        by_method = defaultdict(float)
        status_count = defaultdict(int)
        for r in u.rows:
            rows.append([r["unit"], name_of(norm_method(r["method"])), r["scale"],
                         r["variant"] or "default", r["status"], f"{r['wall_s']:.1f}"])
            if math.isfinite(r["wall_s"]):
                total += r["wall_s"]
                by_method[norm_method(r["method"])] += r["wall_s"]
            status_count[r["status"]] += 1
        out += md_table(["unit", "method", "|Tk|", "variant", "status", "wall s"], rows)
        out.append("")
        out.append(f"Total wall time of the units: {total:.1f} s ({total / 3600:.2f} h); "
                   "by method: " + ", ".join(f"{name_of(m)} {t:.1f} s" for m, t in
                                             sorted(by_method.items(),
                                                    key=lambda x: method_sort_key(x[0]))) +
                   ". Units by status: " +
                   ", ".join(f"{k or '(empty)'} {v}" for k, v in sorted(status_count.items())) +
                   ".")
        in_metrics = {(m, s, v) for (m, s, v) in data.groups("eval")}
        lacking = [r["unit"] for r in u.rows
                   if (norm_method(r["method"]), r["scale"], r["variant"] or "default")
                   not in in_metrics]
        if lacking:
            out.append("")
            out.append("Units with no evaluation rows in metrics.csv: " + ", ".join(lacking) + ".")
    out.append("")
    out.append("### Software versions (versions.txt)")
    out.append("")
    if data.versions is None:
        out.append("versions.txt: not found.")
    else:
        out += ["```"] + data.versions.rstrip("\n").splitlines()[:100] + ["```"]
    out.append("")
    out.append("### Configuration (config.yaml)")
    out.append("")
    if not data.config_present:
        out.append("config.yaml: not found.")
    else:
        keys = ["seed", "world.num_tasks", "world.num_stations", "world.uavs_per_station",
                "rl.episodes", "rl.batch_size", "rl.actor_lr", "rl.critic_lr", "rl.tau",
                "rl.gamma", "sharing.sync_interval_steps", "sharing.decay_lambda",
                "satellite.profile", "reward.mu", "reward.omega", "reward.epsilon", "reward.phi"]
        rows = [[k, data.config[k]] for k in keys if k in data.config]
        out.append("The exact configuration is config.yaml in this folder; selected keys:")
        out.append("")
        out += md_table(["key", "value"], rows) if rows else ["(none of the usual keys found)"]
    out.append("")
    return out


def section_inputs(data, ignored):
    out = ["## Inputs and problems", ""]
    for t in (data.metrics, data.curves_table, data.gaps, data.units):
        if t.status == "ok":
            state = "used"
            if t.ignored_rows:
                state += f", {t.ignored_rows} row(s) ignored"
        elif t.status == "missing":
            state = "missing" + (" (optional)" if t.name == "gaps.csv" else "") + \
                (", ignored" if t.name != "gaps.csv" else "")
        else:
            state = f"unusable, ignored ({t.reason})"
        out.append(f"- `{t.name}`: {state}.")
        for p in t.problems[:MAX_PROBLEMS_LISTED]:
            out.append(f"  - {p}")
        if len(t.problems) > MAX_PROBLEMS_LISTED:
            out.append(f"  - ... {len(t.problems) - MAX_PROBLEMS_LISTED} more (see stderr)")
    for name, present in (("plan.txt", data.plan is not None),
                          ("versions.txt", data.versions is not None),
                          ("config.yaml", data.config_present)):
        out.append(f"- `{name}`: {'used' if present else 'missing'}.")
    if data.duplicates:
        out.append(f"- metrics.csv: {data.duplicates} exact duplicate row(s) counted once.")
    if ignored:
        out.append("")
        out.append("Ignored inputs: " + "; ".join(ignored) + ".")
    out.append("")
    return out


def section_beyond(data, figs):
    out = ["## Beyond the paper", ""]
    scales = data.scales("eval")
    methods = data.methods("eval")
    # communication
    out.append("### Communication")
    out.append("")
    if figs.get("communication"):
        out.append("![communication](figures/communication.png)")
        out.append("")
        out.append("The numbers are in the Results tables (duplicate_visits, satellite_messages, "
                   "satellite_bytes, satellite_cost).")
        out.append("")
        cost = [data.summary(m, s, "satellite_cost") for m in methods for s in scales]
        if cost and all(c is None or c.mean == 0 for c in cost):
            out.append("Every default variant's satellite cost is 0: the ideal link "
                       "(satellite.profile = ideal) charges nothing; the link sweep prices it.")
            out.append("")
    else:
        if data.methods():
            out.append("Not drawn: no duplicate-visit or satellite metrics in metrics.csv.")
        else:
            out.append("Not drawn: no unit of a method's default variant (the variants are in "
                       "the Variants table and the link figures below).")
        out.append("")
    # trade-off
    out.append("### Performance vs link cost")
    out.append("")
    t = figs.get("link_tradeoff")
    if t:
        out.append("![link trade-off](figures/link_tradeoff.png)")
        out.append("")
        rows = []
        for sc in t["scales"]:
            for (profile, loss), vs in sorted(t["sets"][sc].items()):
                for t0, v in vs:
                    rows.append([sc, f"CoUAV-Pro {v}", profile, f"{loss:g}", f"{t0:g}"] +
                                [data.cell("couav-pro", sc, k, v) for k in
                                 ("average_reward", "collection_rate", "satellite_bytes",
                                  "satellite_cost")])
            for m, what in (("masac", "no link"), ("sac", "every step")):
                ref = reference_variant(data, m, sc)
                label = name_of(m) + ("" if ref == "default" else f" {ref}")
                rows.append([sc, label, what, "", ""] +
                            [data.cell(m, sc, k, ref) for k in
                             ("average_reward", "collection_rate", "satellite_bytes",
                              "satellite_cost")])
        out += md_table(["|Tk|", "method", "profile", "loss", "T0", "average_reward",
                         "collection_rate", "satellite_bytes", "satellite_cost"], rows)
        out.append("")
        out.append(f"x axis: `{t['x']}` (the cost when any point has one, else bytes). "
                   "The default variant counts as the configuration's T0 and profile.")
    else:
        out.append("Not drawn: no CoUAV-Pro variants with at least two values of T0.")
    out.append("")
    # degradation
    out.append("### Degradation under link profiles and loss")
    out.append("")
    d = figs.get("link_degradation")
    if d:
        out.append("![link degradation](figures/link_degradation.png)")
        out.append("")
        rows = []
        for sc in sorted(d):
            t0, cells = d[sc]
            for (profile, loss), v in sorted(cells.items(), key=lambda x: (
                    PROFILE_ORDER.index(x[0][0]) if x[0][0] in PROFILE_ORDER else 9, x[0])):
                rows.append([sc, f"{t0:g}", profile, f"{loss:g}", v] +
                            [data.cell("couav-pro", sc, k, v) for k in
                             ("average_reward", "collection_rate", "duplicate_visits",
                              "satellite_lost")])
        out += md_table(["|Tk|", "T0", "profile", "loss", "variant", "average_reward",
                         "collection_rate", "duplicate_visits", "satellite_lost"], rows)
    else:
        out.append("Not drawn: no CoUAV-Pro variants naming a link profile or loss rate.")
    out.append("")
    # decay gap
    out.append("### Decay gap: expected E(ΔV) (§V-C) next to measured")
    out.append("")
    rows = []
    for sc in scales:
        for v in data.variants("couav-pro", sc):
            e = data.summary("couav-pro", sc, "decay_gap_expected", v)
            mm = data.summary("couav-pro", sc, "decay_gap_measured", v)
            p = data.summary("couav-pro", sc, "contact_probability", v)
            if e or mm:
                rows.append([sc, v, fmt_ci(p), fmt_ci(e), fmt_ci(mm),
                             str(mm.n if mm else 0)])
    if rows:
        out += md_table(["|Tk|", "CoUAV-Pro variant", "contact probability p", "expected E(ΔV)",
                         "measured", "n"], rows)
        out.append("")
        out.append("Measured: per station and T0 interval, I_n(0)·e^{−λ·n} with n the steps in "
                   "which the station heard from no other station, averaged over the round "
                   "(fleet simulator); expected: §V-C's binomial sum with the round's measured "
                   "per-pair contact probability p.")
    else:
        out.append("No CoUAV-Pro rounds with decay_gap_expected / decay_gap_measured.")
    out.append("")
    # gap to ALNS
    out.append("### Gap to the classical reference (ALNS) at full scale")
    out.append("")
    rows = []
    for m in methods:
        if m == REFERENCE:
            continue
        cells = []
        for sc in scales:
            ref = data.series(REFERENCE, sc, "objective")
            mine = data.series(m, sc, "objective")
            if not ref or not mine:
                cells.append("not run")
                continue
            ref_by = {(k[1], k[2]): v for k, v in ref.items()}
            pairs = [(v, ref_by[(k[1], k[2])]) for k, v in mine.items()
                     if (k[1], k[2]) in ref_by and ref_by[(k[1], k[2])] != 0]
            if len(pairs) >= 2:
                s = Summary([100.0 * (r - v) / abs(r) for v, r in pairs])
                cells.append(f"{fmt_ci(s)} % (paired, n={s.n})")
            else:
                a, b = Summary(list(mine.values())), Summary(list(ref.values()))
                cells.append(f"{100.0 * (b.mean - a.mean) / abs(b.mean):.2f} % (of means)"
                             if b.mean else "n/a")
        if any(c != "not run" for c in cells):
            rows.append([name_of(m)] + cells)
    if rows:
        out.append("Gap = 100 (objective_ALNS − objective) / |objective_ALNS| per evaluation "
                   "scenario (paired by seed and episode), mean ± 95 % CI; positive = worse than "
                   "ALNS. The objective is §IV's Σ v_m − α ΣE_flight − β ΣE_process.")
        out.append("")
        out += md_table(["method"] + [f"|Tk|={s}" for s in scales], rows)
    else:
        out.append("ALNS not run (or no objective metric): no gaps to the reference.")
    out.append("")
    # gap to MILP
    out.append("### Gap to the MILP optimum on small instances (gaps.csv)")
    out.append("")
    g = data.gaps
    if g.status != "ok" or not g.rows:
        out.append(f"gaps.csv: {g.status if g.status != 'ok' else 'empty'}"
                   f"{' (' + g.reason + ')' if g.reason else ''}; no MILP gaps.")
    else:
        groups = defaultdict(list)
        inconsistent = 0
        for r in g.rows:
            groups[(r["tasks"], r["uavs"], norm_method(r["method"]))].append(r)
            if r["optimum"] and math.isfinite(r["gap_percent"]):
                expect = 100.0 * (r["optimum"] - r["objective"]) / abs(r["optimum"])
                if abs(expect - r["gap_percent"]) > 1e-6 * max(1.0, abs(expect)) + 1e-6:
                    inconsistent += 1
        rows = []
        for (tasks, uavs, m), rs in sorted(groups.items(),
                                           key=lambda x: (x[0][0], x[0][1],
                                                          method_sort_key(x[0][2]))):
            s = Summary([r["gap_percent"] for r in rs])
            at_opt = sum(1 for r in rs if abs(r["gap_percent"]) <= 1e-6)
            rows.append([tasks, uavs, name_of(m), f"{fmt_ci(s)} %", s.n, at_opt])
        out += md_table(["tasks", "UAVs", "method", "gap to optimum", "instances",
                         "at optimum"], rows)
        if inconsistent:
            out.append("")
            out.append(f"{inconsistent} row(s) of gaps.csv have gap_percent different from "
                       "100 (optimum − objective)/optimum; the file's gap_percent is shown.")
    out.append("")
    return out


REASON_TEXT = {
    "budget": "**Training budget.** {budget}",
    "warmup": "**Per-station warm-up and fewer updates for the distributed learners.** Each of "
              "CoUAV-Pro's and MASAC's four station agents gets about a quarter of the "
              "transitions, so it starts updating about three times later than the central "
              "SAC and makes fewer updates in the same episodes (docs/LEARNING.md).{updates}",
    "reward": "**Our reward scale.** Eq. (reward)'s μ, ω, ε and Φ are not given in the paper "
              "(config: reward.mu/omega/epsilon/phi are design decisions); absolute rewards "
              "are not comparable, and the relative ones depend on these weights.",
    "encoder": "**The encoder.** Every learner chooses among the 12 cheapest feasible tasks and "
               "'return' only when none is left, so an untrained network is already far above "
               "RND (docs/LEARNING.md, an earlier 30-episode run: 2.62 vs 1.66 at 110 tasks); "
               "differences between the "
               "DRL methods are compressed and the DRL-vs-GA/RND gaps are partly the encoder's.",
    "critic": "**CoUAV-Pro's critic input.** At sync steps our critic gets a 16-feature summary "
              "(recency of each station's news and the other stations' claims on the "
              "candidates), not the other agents' raw observations and actions.",
    "ga": "**GA budget.** Our GA ({ga}) plans the whole round centrally with an exact model of "
          "the round (docs/PLANNERS.md); the paper's GA is unspecified beyond Wen et al., so "
          "where GA sits in the ordering depends on this budget.",
    "eval": "**Evaluation vs training reward.** The paper's 2.05/2.11/1.69/1.60 are training "
            "rewards after 400 episodes; our tables are on unseen evaluation scenarios with "
            "the greedy (most likely) action.",
    "seeds": "**Few training runs.** {runs} The CIs cover the variation over evaluation "
             "scenarios, not over training seeds, so a lucky or unlucky training run shifts a "
             "whole row.",
    "link": "**The link.** The default variant's satellite link profile is '{profile}'"
            "{ideal}; the paper's link is unspecified.",
}


def section_reasons(data, reasons):
    out = ["## Where claims do not reproduce: plausible reasons", ""]
    if not reasons:
        out.append("Every claim checked reproduced; nothing to explain.")
        out.append("")
        return out
    budgets = []
    short = False
    for sc in data.scales():
        for m in DRL_METHODS:
            _, _, lengths = final_training_summary(data, m, sc)
            if lengths:
                budgets.append(f"{name_of(m)}@{sc}: {max(lengths)}")
                short = short or max(lengths) < PAPER_EPISODES
    budget = ("Training episodes per method and scale: " + ", ".join(budgets) +
              f" (paper: {PAPER_EPISODES})." if budgets else "No training curves were found.")
    if short:
        budget += " Training shorter than the paper's 400 episodes favours the central methods, " \
                  "whose single agent starts learning first."
    updates = []
    for sc in data.scales():
        for m in DRL_METHODS:
            last = data.curve_tag_last(m, sc, "updates")
            if last:
                updates.append(f"{name_of(m)}@{sc}: {fmt_num(max(last))}")
    up = (" Updates at the end of training: " + ", ".join(updates) + ".") if updates else ""
    runs = []
    for sc in data.scales():
        for m in DRL_METHODS:
            n = len(data.reward_curve(m, sc))
            if n:
                runs.append(f"{name_of(m)}@{sc}: {n}")
    runs = ("Training runs (curves) per method and scale: " + ", ".join(runs) + "."
            if runs else "No training curves were found.")
    pop = data.config.get("planners.ga_population")
    gen = data.config.get("planners.ga_generations")
    ga = (f"population {pop}, {gen} generations, from config.yaml" if pop and gen
          else "budget not in config.yaml")
    profile = str(data.config_value("satellite.profile", "ideal"))
    ideal = " (no latency, loss or cost)" if profile == "ideal" else ""
    keys = ["budget", "warmup", "reward", "encoder", "critic", "eval", "seeds", "link"]
    if "ordering" in reasons:
        keys.insert(5, "ga")
    for k in keys:
        out.append("- " + REASON_TEXT[k].format(budget=budget, updates=up, runs=runs, ga=ga,
                                                 profile=profile, ideal=ideal))
    out.append("")
    out.append("These are candidate explanations, not measured causes; the claims above are "
               "stated as measured.")
    out.append("")
    return out


AMBIGUITIES = [
    "**'≳' between SAC and CoUAV-Pro.** Read as 'SAC better or indistinguishable': it fails "
    "only if CoUAV-Pro is better with separate CIs. Whether CoUAV-Pro 'approaches' SAC is a "
    "separate claim (`approaches-sac/*`): within 5 % of SAC's mean or overlapping CIs — the "
    "5 % is our choice (the paper's own reward gap at 170 is 2.8 %).",
    "**Direction of processing time and energy.** Lower is better: the paper says CoUAV-Pro "
    "'not only achieves lower task processing times but also outperforms ... in energy', and "
    "calls SAC's energy the lowest as a merit. But the paragraph on Fig. (delay) says CoUAV-Pro "
    "and SAC take *longer* than the other RL methods and GA returns sooner, which contradicts "
    "the ordering on that criterion. Both are checked: the ordering with lower = better "
    "(`ordering/processing_time_s/*`) and the paragraph as written (`processing-time-text`); "
    "they cannot both reproduce.",
    "**UAV utilisation.** Treated as higher is better ('outperforming ... in all six "
    "criteria'), although the paper also blames RND for 'over-utilization of UAV resources'. "
    "Our utilisation is airborne time / (UAVs × round time).",
    "**All pairs or adjacent pairs.** The chain implies 15 pairwise orderings; all 15 are "
    "checked (the text also claims CoUAV-Pro beats every method but SAC directly).",
    "**Which reward the 170-task numbers are.** The paper gives them 'after stabilizing at 400 "
    "training episodes', i.e. training rewards; we compare both the final training window and "
    "the evaluation episodes, as ratios to SAC (the paper leaves out the reward "
    "hyperparameters). The ratio's CI is the delta method with Welch–Satterthwaite degrees "
    "of freedom.",
    "**'Around 60 %'.** Read as 50–70 % for MASAC's and DQN's collection rate at every scale.",
    "**'DQN quickly reaches stability'.** Measured as the episode at which the smoothed "
    "reward has covered 95 % of its rise from the first to the last window; one curve each, "
    "so never better than PARTLY.",
    "**'Completion rates remain relatively consistent at 150 and 170' and 'minimal variation in "
    "energy among the RL methods'.** Too vague to test; the numbers are in the tables (the energy "
    "spread is printed in `energy-text`).",
    "**E(ΔV).** §V-C's formula is the expectation of the decayed value I_n(0)e^{−λ n}, not of a "
    "gap 1 − e^{−λ n}; we compare like with like (the fleet simulator measures the same "
    "quantity), and note that Algorithm 1's own recursion decays as e^{−λ d(d+1)/2}, not "
    "e^{−λ d}.",
    "**Significance.** 'Holds' means non-overlapping 95 % CIs, which is stricter than a "
    "two-sample test at 5 %; no correction for the many comparisons is made.",
]


def write_report(data, figs, claims, pair_tables, reasons, notes, ignored, out_path):
    lines = [f"# Experiment report: {', '.join(sorted(data.run_ids)) or '(no run id)'}", "",
             f"Generated by `scripts/report.py` from `{os.path.abspath(data.folder)}`. Paper: "
             "CoUAV-Pro §VI (../shared/paper/couav-pro.tex).", ""]
    counts = defaultdict(int)
    for v, _, _ in claims.lines:
        counts[v] += 1
    lines.append("**Claims:** " + ", ".join(f"{counts[k]} {k}" for k in
                                             (REPRODUCED, PARTLY, NOT_REPRODUCED, NOTRUN)) +
                 " (details in [Claims](#claims)).")
    lines.append("")
    lines += [f"- {n}" for n in notes]
    if notes:
        lines.append("")
    lines += section_run(data)
    lines += section_inputs(data, ignored)
    lines += section_results(data)
    lines += ["## Figures", "",
              "### Convergence (paper Fig. convergence)", "",
              "![convergence](figures/convergence.png)" if figs.get("convergence_drawn") else
              "No training curves: figures/convergence.png shows empty panels.", "",
              "### Overall performance (paper Fig. overall performance)", "",
              "![overall](figures/overall.png)", ""]
    lines += section_beyond(data, figs)
    lines += ["## Claims", "",
              "One line per claim of the paper (§VI-B), each REPRODUCED / PARTLY / NOT "
              "REPRODUCED / NOT RUN, with our numbers (mean ± 95 % CI over evaluation episodes "
              "unless stated). For an ordering: REPRODUCED = every pair holds with separate CIs "
              "(or ≈ where the paper writes ≳); NOT REPRODUCED = at least one pair is reversed "
              "with separate CIs; PARTLY = the rest (some pairs hold only in the means, or are "
              "reversed only in the means). Pairs with a method not run are left out and listed. "
              "Processing time and energy are lower-is-better: the paper's text calls CoUAV-Pro's "
              "'lower task processing times' and SAC's 'lowest energy consumption' merits, so "
              "'A > B' there means A's value is smaller (but see `processing-time-text` and "
              "Ambiguities).",
              ""]
    lines += claims.markdown()
    lines.append("")
    lines += section_pairs(data, pair_tables)
    lines += section_reasons(data, reasons)
    lines += ["## Ambiguities in the paper and how they are treated", ""]
    lines += [f"- {a}" for a in AMBIGUITIES]
    lines.append("")
    write_atomically(out_path, ("\n".join(lines) + "\n").encode("utf-8"))


def write_failure_report(data, out_path):
    lines = ["# Experiment report: not produced", "",
             f"`metrics.csv` in `{os.path.abspath(data.folder)}` is unusable: "
             f"{data.metrics.reason or data.metrics.status}. No tables, figures or claims.", ""]
    lines += section_inputs(data, [])
    write_atomically(out_path, ("\n".join(lines) + "\n").encode("utf-8"))


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        sys.stderr.write(__doc__)
        return 2
    folder = argv[1]
    if not os.path.isdir(folder):
        sys.stderr.write(f"report.py: {folder}: not a directory\n")
        return 2
    data = Data(folder)
    for t in (data.metrics, data.curves_table, data.gaps, data.units):
        for p in t.problems:
            sys.stderr.write(f"report.py: {p}\n")
    report_path = os.path.join(folder, "report.md")
    if data.metrics.status != "ok":
        why = "file not found" if data.metrics.status == "missing" else data.metrics.reason
        data.metrics.reason = why
        sys.stderr.write(f"report.py: metrics.csv unusable ({why}); report.md says so\n")
        write_failure_report(data, report_path)
        return 1

    ignored = []
    for t in (data.curves_table, data.gaps, data.units):
        if t.status == "unusable":
            ignored.append(f"{t.name} (whole file: {t.reason})")  # details under Inputs
        elif t.status == "missing" and t.name != "gaps.csv":
            ignored.append(f"{t.name} (missing)")
        if t.status == "ok" and t.ignored_rows:
            ignored.append(f"{t.ignored_rows} row(s) of {t.name}")
    if data.metrics.ignored_rows:
        ignored.append(f"{data.metrics.ignored_rows} row(s) of metrics.csv")

    figdir = os.path.join(folder, "figures")
    os.makedirs(figdir, exist_ok=True)
    figs = {}
    figs["convergence_drawn"] = figure_convergence(data, os.path.join(figdir, "convergence.png"))
    figure_overall(data, os.path.join(figdir, "overall.png"))
    optional = {
        "communication": figure_communication,
        "link_tradeoff": figure_link_tradeoff,
        "link_degradation": figure_link_degradation,
    }
    for name, fn in optional.items():
        path = os.path.join(figdir, name + ".png")
        figs[name] = fn(data, path)
        if not figs[name] and os.path.exists(path):
            os.unlink(path)  # a stale figure of an earlier report would contradict this one

    claims, notes = Claims(), []
    pair_tables, reasons = build_claims(data, claims, notes)
    if any(v in (PARTLY, NOT_REPRODUCED) for v, _, _ in claims.lines):
        reasons.add("any")
    write_report(data, figs, claims, pair_tables, reasons, notes, ignored, report_path)
    counts = defaultdict(int)
    for v, _, _ in claims.lines:
        counts[v] += 1
    print(f"report.py: wrote {report_path} and figures/ ("
          + ", ".join(f"{counts[k]} {k}" for k in (REPRODUCED, PARTLY, NOT_REPRODUCED, NOTRUN))
          + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
