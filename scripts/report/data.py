"""The results folder in memory: every input read, metrics.csv indexed by (phase, method,
scale, variant), and the queries the figures, sections and claims ask of it. Summaries are
seed-aware (report.seeds): across training seeds where a group has several, over the
evaluation scenarios of its one run otherwise."""
import math
import re
from collections import defaultdict

from report.inputs import (CURVES_COLUMNS, GAPS_COLUMNS, GAPS_OPTIONAL_COLUMNS,
                           METHODS_COLUMNS, METRICS_COLUMNS, OPTIONAL_COLUMNS, UNITS_COLUMNS,
                           Problem, flatten_yaml, read_table, read_text, results_format,
                           validate_curve_row, validate_metric_row)
from report.methods import METRIC_ORDER, method_sort_key, norm_method, use_methods
from report.output import fmt_ci
from report.provenance import read_timeline
from report.seeds import run_sort_key, seed_summary


class Data:
    def __init__(self, folder):
        self.folder = folder
        self.metrics = read_table(folder, "metrics.csv", METRICS_COLUMNS, validate_metric_row)
        self.curves_table = read_table(folder, "training_curves.csv", CURVES_COLUMNS,
                                       validate_curve_row, OPTIONAL_COLUMNS)
        self.gaps = read_table(folder, "gaps.csv", GAPS_COLUMNS, optional=GAPS_OPTIONAL_COLUMNS)
        self.units = read_table(folder, "units.csv", UNITS_COLUMNS, optional=OPTIONAL_COLUMNS)
        self.methods_table = read_table(folder, "methods.csv", METHODS_COLUMNS)
        self.plan = read_text(folder, "plan.txt")
        self.versions = read_text(folder, "versions.txt")
        self.timeline = read_timeline(folder)
        self.format_text = read_text(folder, "format.txt")
        self.format = results_format(self.format_text)
        config_text = read_text(folder, "config.yaml")
        self.config_present = config_text is not None
        self.config = flatten_yaml(config_text) if config_text else {}
        # group -> metric -> {(unit, seed, episode): value}; group = (phase, method, scale,
        # variant); a (unit, seed) is one training run
        self.values = defaultdict(lambda: defaultdict(dict))
        self.unit_seeds = defaultdict(set)  # unit -> seeds of its metrics.csv rows
        self.run_ids = set()
        self.duplicates = 0
        if self.metrics.status == "ok":
            self._index_metrics()
            if not self.values:
                self.metrics.unusable(0, "no usable rows")
        # (method, scale, variant, unit, seed) -> tag -> {step: v}; seed None in old folders
        self.curves = defaultdict(dict)
        if self.curves_table.status == "ok":
            self._index_curves()
        self._use_methods()
        self._summaries = {}
        self._multi_seed = None

    def _use_methods(self):
        """The method lists of report.methods from methods.csv; without it, the methods found
        in metrics.csv by name only (none of the paper's, a learner or central), and no claim is
        assessed (Inputs and Claims say why)."""
        rows = self.methods_table.rows if self.methods_table.status == "ok" else []
        self.methods_known = bool(rows)
        if not rows:
            found = sorted({m for (_, m, _, _) in self.values})
            rows = [{"name": m, "label": m, "learns": False, "distributed": True,
                     "in_paper": False} for m in found]
            self.methods_table.problems.append(Problem(
                "methods.csv", 0, "no method table: methods are shown by name, and none counts "
                                  "as one of the paper's methods, a learner or a central method "
                                  "(no claim is assessed)"))
        use_methods(rows)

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
            self.unit_seeds[r["unit"]].add(r["seed"])
            group = (r["phase"], method, r["scale"], variant)
            self.values[group][r["metric"]][(r["unit"], r["seed"], r["episode"])] = r["value"]
        self.metrics.rows = []  # indexed; free the memory

    def _index_curves(self):
        seen = {}
        for r in self.curves_table.rows:
            key = (r["unit"], r["seed"], r["tag"], r["step"])
            if key in seen:
                if seen[key][1] != r["value"]:
                    self.curves_table.problem(r["_line"], f"repeats line {seen[key][0]} (unit "
                                                          f"{r['unit']}, step {r['step']}, "
                                                          f"{r['tag']}) with another value; "
                                                          "ignored")
                continue
            seen[key] = (r["_line"], r["value"])
            g = (norm_method(r["method"]), r["scale"], r["variant"] or "default", r["unit"],
                 r["seed"])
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
        """SeedSummary (report.seeds) of the group's metric, or None without data."""
        key = (method, scale, metric, variant, phase)
        if key not in self._summaries:
            series = self.series(method, scale, metric, variant, phase)
            self._summaries[key] = seed_summary(series)
        return self._summaries[key]

    @property
    def multi_seed(self):
        """Does any (method, scale, variant) have several training runs (evaluation rows or
        training curves)? The report's seed sections and texts depend on it; a folder of one
        run per group reads as it always did."""
        if self._multi_seed is None:
            runs = defaultdict(set)
            for (ph, m, s, v), by_metric in self.values.items():
                if ph == "eval":
                    for series in by_metric.values():
                        runs[(m, s, v)].update((u, seed) for (u, seed, _) in series)
            for (m, s, v, unit, seed) in self.curves:
                runs[("curve", m, s, v)].add((unit, seed))
            self._multi_seed = any(len(r) >= 2 for r in runs.values())
        return self._multi_seed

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

    def seed_of(self, unit, seed):
        """A run's seed: the curve's own, else the unit's only seed in metrics.csv, else None."""
        if seed is not None:
            return seed
        found = self.unit_seeds.get(unit, set())
        return next(iter(found)) if len(found) == 1 else None

    def reward_curves_by_seed(self, method, scale, variant="default"):
        """[((unit, seed), {step: reward})] in sorted seed order, one per training run:
        training_curves.csv's average_reward, or metrics.csv's train phase for units without
        one."""
        out = []
        units_with_curve = set()
        for (m, s, v, unit, seed), tags in self.curves.items():
            if m == method and s == scale and v == variant and "average_reward" in tags:
                out.append(((unit, self.seed_of(unit, seed)), dict(tags["average_reward"])))
                units_with_curve.add(unit)
        by_run = defaultdict(dict)
        for (unit, seed, ep), val in self.series(method, scale, "average_reward", variant,
                                                 "train").items():
            if unit not in units_with_curve:
                by_run[(unit, seed)][ep] = val
        out.extend(by_run.items())
        return sorted(out, key=lambda x: run_sort_key(x[0]))

    def reward_curve(self, method, scale, variant="default"):
        """List of per-run curves {step: reward} (reward_curves_by_seed without the keys)."""
        return [c for _, c in self.reward_curves_by_seed(method, scale, variant)]

    def curve_tag_last(self, method, scale, tag, variant="default"):
        vals = []
        for (m, s, v, unit, seed), tags in self.curves.items():
            if m == method and s == scale and v == variant and tag in tags and tags[tag]:
                vals.append(tags[tag][max(tags[tag])])
        return vals


def variant_sort_key(v):
    """'default' first, then natural order: T0=5 before T0=20."""
    parts = re.split(r"(\d+(?:\.\d+)?)", v)
    return (v != "default", [(0, float(p), "") if re.fullmatch(r"\d+(?:\.\d+)?", p) else
                             (1, 0.0, p) for p in parts if p])
