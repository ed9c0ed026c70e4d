"""The sections of report.md about the run and its data: what was run, the inputs and their
problems, the results tables and the pairwise orderings; and report.md itself."""
import math
import os
from collections import defaultdict

from report.beyond import section_beyond
from report.claim_context import ordering_pairs, pair_label
from report.data import variant_sort_key
from report.methods import (CRITERIA, CRITERION_LABEL, DRL_METHODS, METRIC_LABEL,
                            PAPER_METHODS, REFERENCE, method_sort_key, name_of, norm_method)
from report.output import fmt_ci, md_table, write_atomically
from report.provenance import provenance_lines
from report.reasons import ambiguities, section_reasons
from report.seed_sections import convergence_lines, section_paired
from report.seeds import SEEDS, count_text, interval_label, row_interval_text
from report.stats import NOT_REPRODUCED, NOTRUN, PARTLY, REPRODUCED, STATUS_MARK, \
    final_training_summary

MAX_PROBLEMS_LISTED = 40  # per file, in report.md (all go to stderr)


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
    """(rows, the n of the cells, each row's [(scale, interval label)], the kinds of interval,
    the scenario counts per run)."""
    ns, kinds, scenarios = set(), set(), set()
    rows, labels = [], []
    for m in methods:
        cells, row_labels = [], []
        for sc in scales:
            s = data.summary(m, sc, metric, variant, phase)
            cells.append(data.cell(m, sc, metric, variant, phase))
            if s:
                ns.add(s.n)
                kinds.add(s.kind)
                scenarios.update(s.scenarios)
                row_labels.append((sc, interval_label(s)))
        if any(c not in ("not run", "no data") for c in cells):
            rows.append([name_of(m)] + cells)
            labels.append(row_labels)
    return rows, ns, labels, kinds, sorted(scenarios)


def section_results(data):
    out = ["## Results: evaluation episodes, mean ± 95 % CI", ""]
    methods = data.methods("eval")
    missing = [m for m in PAPER_METHODS + [REFERENCE] if m not in methods]
    for m in missing:
        out.append(f"- {name_of(m)}: not run (no evaluation rows).")
    out += ([""] if missing else []) + [RESULTS_SEEDS if data.multi_seed else RESULTS_ONE, ""]
    out += metric_tables(data)
    out += training_table(data)
    out += variants_table(data)
    return out


RESULTS_ONE = (
    "Each cell is the mean over the evaluation episodes of the method's default variant "
    "± the half-width of the 95 % Student-t confidence interval, t(0.975, n−1)·s/√n; "
    "'not run' means no data. n is given per table.")
RESULTS_SEEDS = (
    "Every method and every training seed is evaluated on the same held-out scenarios. For a "
    "method with several training seeds a cell is the mean over the seeds of each seed's mean "
    "over the evaluation scenarios of the default variant ± the half-width of the 95 % "
    "Student-t interval across the seeds, t(0.975, n−1)·s/√n with n the seeds and s the "
    "standard deviation of the per-seed means; for a method run once (one seed, or a method "
    "that does not train) it is the mean over the scenarios ± the t interval over the "
    "scenarios, as for a single-seed run. The last column of each table says which interval "
    "the row carries; 'not run' means no data.")


def metric_tables(data):
    """One table per metric of the evaluation episodes, default variants."""
    out = []
    scales = data.scales("eval")
    methods = data.methods("eval")
    excluded = 0
    for metric in data.metrics_present("eval"):
        rows, ns, labels, kinds, scenarios = metric_table(data, metric, methods, scales)
        if not rows:
            continue
        for m in methods:
            for sc in scales:
                s = data.summary(m, sc, metric)
                if s:
                    excluded += s.excluded
        label = CRITERION_LABEL.get(metric, METRIC_LABEL.get(metric, metric))
        header = ["method"] + [f"|Tk|={s}" for s in scales]
        if SEEDS in kinds:
            out.append(f"**{label}** (`{metric}`; {count_text(scenarios)} evaluation scenarios "
                       "per run; 95 % interval of each row in its last column)")
            rows = [r + [row_interval_text(lab)] for r, lab in zip(rows, labels)]
            header.append("95 % interval")
        else:
            n_text = ", ".join(str(n) for n in sorted(ns))
            out.append(f"**{label}** (`{metric}`; n = {n_text} episodes per cell; 95 % CI over "
                       "the evaluation scenarios of one training run)")
        out.append("")
        out += md_table(header, rows)
        out.append("")
    if excluded:
        out.append(f"{excluded} non-finite values (inf/nan) were left out of these statistics.")
        out.append("")
    return out


def training_table(data):
    """The average reward of the final training window."""
    out = []
    rows = []
    for m in DRL_METHODS:
        cells, any_ = [], False
        for sc in data.scales():
            s, windows, lengths = final_training_summary(data, m, sc)
            if s:
                any_ = True
                across = ", CI across runs" if len(lengths) >= 2 else ""
                cells.append(f"{fmt_ci(s)} ({len(lengths)} run(s){across}, {max(lengths)} "
                             f"episodes, last {max(windows)})")
            else:
                cells.append("not run")
        if any_:
            rows.append([name_of(m)] + cells)
    if rows:
        if data.multi_seed:
            out += ["**Average reward at the end of training** (per training run the mean of "
                    "its last max(10, 10 %) training episodes; with several runs the mean over "
                    "them ± the 95 % t interval across the runs; with one, the interval is over "
                    "its final episodes, which are autocorrelated, so it is optimistic)", ""]
        else:
            out += ["**Average reward at the end of training** (last max(10, 10 %) training "
                    "episodes; consecutive episodes are autocorrelated, so the interval is "
                    "optimistic)", ""]
        out += md_table(["method"] + [f"|Tk|={s}" for s in data.scales()], rows)
        out.append("")
    return out


def variants_table(data):
    """The key metrics of every variant other than the default one."""
    out = []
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
        if data.multi_seed:
            s = next((data.summary(m, sc, k, v) for k in key_metrics if data.summary(m, sc, k, v)),
                     None)
            variant_rows[-1].append(interval_label(s))
    if variant_rows:
        out += ["**Variants** (evaluation episodes, mean ± 95 % CI)", ""]
        out += md_table(["method", "|Tk|", "variant"] + key_metrics +
                        (["95 % interval"] if data.multi_seed else []), variant_rows)
        out.append("")
    return out


def section_run(data):
    out = ["## What was run", ""]
    if data.run_ids:
        out.append(f"Run id(s) in metrics.csv: {', '.join(sorted(data.run_ids))}.")
        out.append("")
    out += plan_lines(data)
    out += units_lines(data)
    out += versions_lines(data)
    out += provenance_lines(data.timeline)
    out += config_lines(data)
    return out


def plan_lines(data):
    out = []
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
    return out


def units_lines(data):
    out = []
    out.append("### Units and wall times (units.csv)")
    out.append("")
    u = data.units
    if u.status != "ok":
        out.append(f"units.csv: {u.status} ({u.reason}); wall times unknown.")
    else:
        rows, total = [], 0.0
        by_method = defaultdict(float)
        status_count = defaultdict(int)
        with_seed = "seed" not in u.absent  # units.csv written since units have a seed
        for r in u.rows:
            rows.append([r["unit"], name_of(norm_method(r["method"])), r["scale"],
                         r["variant"] or "default"] +
                        ([r["seed"] if r["seed"] is not None else ""] if with_seed else []) +
                        [r["status"], f"{r['wall_s']:.1f}"])
            if math.isfinite(r["wall_s"]):
                total += r["wall_s"]
                by_method[norm_method(r["method"])] += r["wall_s"]
            status_count[r["status"]] += 1
        out += md_table(["unit", "method", "|Tk|", "variant"] + (["seed"] if with_seed else []) +
                        ["status", "wall s"], rows)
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
    return out


def versions_lines(data):
    out = []
    out.append("### Software versions (versions.txt)")
    out.append("")
    if data.versions is None:
        out.append("versions.txt: not found.")
    else:
        out += ["```"] + data.versions.rstrip("\n").splitlines()[:100] + ["```"]
    out.append("")
    return out


def config_lines(data):
    out = []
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
    for t in (data.metrics, data.curves_table, data.gaps, data.units, data.methods_table):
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
    out.append(f"- `format.txt`: results format {data.format}" +
               (" (missing: a folder from before the format versions)."
                if data.format_text is None else "."))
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


def write_report(data, figs, claims, pair_tables, reasons, notes, ignored, out_path):
    lines = [f"# Experiment report: {', '.join(sorted(data.run_ids)) or '(no run id)'}", "",
             f"Generated by `scripts/report` from `{os.path.abspath(data.folder)}`. Paper: "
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
    lines += section_paired(data)
    lines += ["## Figures", "",
              "### Convergence (paper Fig. convergence)", "",
              "![convergence](figures/convergence.png)" if figs.get("convergence_drawn") else
              "No training curves: figures/convergence.png shows empty panels.", ""]
    lines += convergence_lines(data)
    lines += ["### Overall performance (paper Fig. overall performance)", "",
              "![overall](figures/overall.png)", ""]
    lines += section_beyond(data, figs)
    lines += ["## Claims", "", CLAIMS_INTRO + (CLAIMS_SEEDS if data.multi_seed else ""), ""]
    lines += claims.markdown()
    lines.append("")
    lines += section_pairs(data, pair_tables) if pair_tables else []
    lines += section_reasons(data, reasons)
    lines += ["## Ambiguities in the paper and how they are treated", ""]
    lines += [f"- {a}" for a in ambiguities(data.multi_seed)]
    lines.append("")
    write_atomically(out_path, ("\n".join(lines) + "\n").encode("utf-8"))


CLAIMS_INTRO = (
    "One line per claim of the paper (§VI-B), each REPRODUCED / PARTLY / NOT "
    "REPRODUCED / NOT RUN, with our numbers (mean ± 95 % CI over evaluation episodes "
    "unless stated). For an ordering: REPRODUCED = every pair holds with separate CIs "
    "(or ≈ where the paper writes ≳); NOT REPRODUCED = at least one pair is reversed "
    "with separate CIs; PARTLY = the rest (some pairs hold only in the means, or are "
    "reversed only in the means). Pairs with a method not run are left out and listed. "
    "Processing time and energy are lower-is-better: the paper's text calls CoUAV-Pro's "
    "'lower task processing times' and SAC's 'lowest energy consumption' merits, so "
    "'A > B' there means A's value is smaller (but see `processing-time-text` and "
    "Ambiguities).")


CLAIMS_SEEDS = (
    " With several training seeds, a learner's number is the mean over its seeds ± the 95 % "
    "t interval across the seeds (n = seeds, given in each ordering line); a method run once "
    "keeps the interval over the evaluation scenarios. 'CIs overlap' then compares these "
    "intervals as they are; the paired differences (section above) compare the methods on the "
    "same scenarios.")


def write_failure_report(data, out_path):
    lines = ["# Experiment report: not produced", "",
             f"`metrics.csv` in `{os.path.abspath(data.folder)}` is unusable: "
             f"{data.metrics.reason or data.metrics.status}. No tables, figures or claims.", ""]
    lines += section_inputs(data, [])
    write_atomically(out_path, ("\n".join(lines) + "\n").encode("utf-8"))
