"""The sections of report.md that exist because learners are trained with several seeds: the
paired differences on the shared held-out scenarios, and where each seed's training curve
flattens. Both appear only when some (method, scale, variant) has several training runs, so a
single-seed folder's report reads as it always did (docs/EXPERIMENTS.md, "Training seeds")."""
import math

from report.data import variant_sort_key
from report.methods import CRITERIA, DRL_METHODS, REFERENCE, method_sort_key, name_of
from report.output import fmt_ci, md_table
from report.seeds import (FLATTEN_RULE, PAIRED_METRICS, SEEDS, count_text, flatten_episode,
                          flatten_summary, interval_label, paired_difference)

HIGHER_BETTER = {m: hb for m, _, hb in CRITERIA}


def present_at(data, scale, variant):
    return sorted({m for (m, s, v) in data.groups("eval") if s == scale and v == variant},
                  key=method_sort_key)


def best_planner(data, scale, variant, present):
    """ALNS where it was run, else the method that does not learn with the highest mean
    average reward at this scale and variant; None if no such method."""
    planners = [m for m in present if m not in DRL_METHODS]
    if REFERENCE in planners:
        return REFERENCE
    scored = [(data.summary(m, scale, "average_reward", variant), m) for m in planners]
    scored = [(s.mean, m) for s, m in scored if s and s.n and math.isfinite(s.mean)]
    return max(scored)[1] if scored else None


def main_comparisons(data, scale, variant):
    """(a, b) pairs: each learner vs SAC, each learner vs the best planner, CoUAV-Pro vs
    MASAC; only methods run at this scale and variant, each pair once."""
    present = present_at(data, scale, variant)
    learners = [m for m in DRL_METHODS if m in present]
    pairs = [(m, "sac") for m in learners if m != "sac" and "sac" in present]
    best = best_planner(data, scale, variant, present)
    if best:
        pairs += [(m, best) for m in learners]
    if "couav-pro" in present and "masac" in present:
        pairs.append(("couav-pro", "masac"))
    return list(dict.fromkeys(pairs))


def reading(a, b, d, metric):
    """Where 0 lies relative to the interval of a − b, and who is better when it is outside."""
    if not d.has_ci:
        return "no interval (n < 2)"
    if d.lo <= 0.0 <= d.hi:
        return "0 inside the CI"
    higher = a if d.lo > 0 else b
    hb = HIGHER_BETTER.get(metric)
    better = "" if hb is None else \
        f": {name_of(higher if hb else (b if higher == a else a))} better"
    return f"0 outside the CI{better}"


def paired_rows(data, metric):
    rows = []
    groups = sorted({(s, v) for (_, s, v) in data.groups("eval")},
                    key=lambda g: (variant_sort_key(g[1]), g[0]))
    for scale, variant in groups:
        for a, b in main_comparisons(data, scale, variant):
            d = paired_difference(data.series(a, scale, metric, variant),
                                  data.series(b, scale, metric, variant))
            if d is None:
                continue
            rows.append([f"{name_of(a)} − {name_of(b)}", scale, variant, fmt_ci(d.summary),
                         interval_label(d), d.seeds if d.kind == SEEDS else "1 run",
                         count_text(d.scenarios), d.pairing.replace("b's", f"{name_of(b)}'s"),
                         reading(a, b, d, metric)])
    return rows


def section_paired(data):
    if not data.multi_seed:
        return []
    out = ["## Paired differences on the same held-out scenarios", "",
           "Every method and every training seed is evaluated on the same held-out scenarios, so "
           "two methods can be compared scenario by scenario (paired by |Tk|, variant and "
           "evaluation episode). For a − b: per training seed of a, the mean over the shared "
           "scenarios of (a − b); then the mean over a's seeds ± the 95 % Student-t interval "
           "across them (n − 1 d.o.f., n = a's seeds). When b has as many seeds as a (two or "
           "more) a's and b's seeds are paired in sorted seed order; otherwise each seed of a "
           "meets b's seed-mean per scenario. When a has one run, the interval is over the "
           "scenarios' differences (labelled so). Comparisons: each learner vs SAC, each "
           "learner vs the best planner present (ALNS where run, else the non-learning method "
           "with the highest mean average reward at that scale and variant), CoUAV-Pro vs "
           "MASAC. n seeds: a's seeds with a difference; scenarios: paired scenarios per seed.",
           ""]
    any_rows = False
    for metric in PAIRED_METRICS:
        if metric not in data.metrics_present("eval"):
            continue
        rows = paired_rows(data, metric)
        if not rows:
            continue
        any_rows = True
        out.append(f"**{metric}** (a − b; {'higher' if HIGHER_BETTER[metric] else 'lower'} is "
                   "better)")
        out.append("")
        out += md_table(["a − b", "|Tk|", "variant", "mean difference ± 95 %", "interval",
                         "n seeds", "scenarios", "pairing", "reading"], rows)
        out.append("")
    if not any_rows:
        out += ["No pair of compared methods shares a scale and variant.", ""]
    return out


def seed_name(run):
    unit, seed = run
    return f"seed {seed}" if seed is not None else unit


def flatten_rows(data):
    rows = []
    for m in DRL_METHODS:
        for scale in data.scales():
            runs = data.reward_curves_by_seed(m, scale)
            runs = [(k, c) for k, c in runs if c]
            if not runs:
                continue
            eps = [flatten_episode(c) for _, c in runs]
            med, span, flat = flatten_summary(eps)
            per = " · ".join(f"{seed_name(k)}: {'not flat' if e is None else e}"
                             for (k, _), e in zip(runs, eps))
            last = max(max(c) for _, c in runs)
            rows.append([name_of(m), scale, len(runs), f"{flat} of {len(runs)}", per, med, span,
                         last])
    return rows


def convergence_lines(data):
    """The convergence figure's caption and the flatten table, with several training seeds."""
    if not data.multi_seed:
        return []
    out = ["With several training seeds, each panel shows per learner the mean over its seeds "
           "of each seed's moving-average reward (solid; training_curves.csv's average_reward "
           "by training episode) and, shaded, the band from the lowest to the highest seed's "
           "moving average at each episode (min–max over seeds, not a confidence interval); a "
           "learner with one run shows its raw curve (faint) and moving average.", ""]
    rows = flatten_rows(data)
    out.append("**Where the training curves flatten.** Per learner and scale, " + FLATTEN_RULE +
               ". Median and range over the seeds; a seed not flat counts as later than any "
               "episode.")
    out.append("")
    if rows:
        out += md_table(["method", "|Tk|", "seeds", "flat", "flatten episode per seed",
                         "median", "range", "last episode"], rows)
    else:
        out.append("No training curves.")
    out.append("")
    return out
