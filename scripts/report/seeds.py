"""Training seeds: a learner is trained once per seed (one unit per seed) and every seed, like
every other method, is evaluated on the same held-out scenarios, identified within a (scale,
variant) by the evaluation episode. This module turns that into statistics:

- seed_summary: the mean over the seeds of each seed's mean evaluation metric, with the 95 %
  Student-t interval across the per-seed means (n - 1 d.o.f.); with one run (one seed, or a
  method that does not train) today's interval over the evaluation scenarios, labelled so;
- paired_difference: the mean difference a - b on the shared scenarios, per seed of a, with the
  t interval across a's seeds;
- flatten_episode: where a training curve flattens (the rule in FLATTEN_RULE);
- seed_band: the mean and min-max band over seeds of the smoothed reward curves.

A training run is a (unit, seed) pair: by the runner's contract a unit is one seed, and keying
on both keeps two seeds apart should a unit ever report two."""
import bisect
import math
from collections import defaultdict

from report.methods import name_of
from report.stats import Summary, moving_average

SEEDS, SCENARIOS = "seeds", "scenarios"  # the two kinds of interval
PAIRED_METRICS = ["average_reward", "collection_rate"]  # the paired-differences tables

# The flatten rule, as the report and docs/EXPERIMENTS.md state it.
FLAT_FIRST, FLAT_WINDOW, FLAT_SPAN, FLAT_TOLERANCE = 100, 50, 100, 0.02
FLATTEN_RULE = (
    f"a seed's reward curve flattens at the first training episode E ≥ {FLAT_FIRST} at which "
    f"its {FLAT_WINDOW}-episode moving average changed by under {FLAT_TOLERANCE * 100:g} % "
    f"(relative) over the preceding {FLAT_SPAN} episodes: |MA(E) − MA(E − {FLAT_SPAN})| < "
    f"{FLAT_TOLERANCE:g} · |MA(E − {FLAT_SPAN})|, with MA(e) the mean reward of the training "
    f"episodes e − {FLAT_WINDOW - 1} … e (fewer at the start); 'not flat by the last episode' "
    "if no such E exists")
NOT_FLAT = "not flat by the last episode"


# ----------------------------------------------------------------------------------------------
# Runs and their summaries

def run_sort_key(run):
    """Sorted seed order (unknown seeds last), then the unit id."""
    unit, seed = run
    return (seed is None, seed if seed is not None else 0, unit)


def seed_runs(series):
    """{(unit, seed, episode): value} -> [((unit, seed), {episode: value})], in sorted seed
    order, one entry per training run."""
    runs = defaultdict(dict)
    for (unit, seed, episode), v in series.items():
        runs[(unit, seed)][episode] = v
    return [(k, runs[k]) for k in sorted(runs, key=run_sort_key)]


class SeedSummary(Summary):
    """A Summary (mean, half, lo, hi, n, sd) of either kind: SEEDS, over the per-seed means (n =
    seeds), or SCENARIOS, over one run's evaluation scenarios (n = scenarios). seeds: runs in
    the group; scenarios: sorted distinct counts of finite scenario values per run; per_seed:
    [((unit, seed), Summary of that run's scenarios)]."""

    def __init__(self, values, kind, seeds, scenarios, per_seed=(), excluded=None):
        super().__init__(values)
        self.kind = kind
        self.seeds = seeds
        self.scenarios = scenarios
        self.per_seed = list(per_seed)
        if excluded is not None:
            self.excluded = excluded  # non-finite scenario values, not seeds, as the tables say


def seed_summary(series):
    """The SeedSummary of one (method, scale, variant, metric) series, or None without data."""
    runs = seed_runs(series)
    if not runs:
        return None
    if len(runs) == 1:
        s = Summary(list(runs[0][1].values()))
        return SeedSummary(list(runs[0][1].values()), SCENARIOS, 1, [s.n], [(runs[0][0], s)])
    per = [(key, Summary(list(eps.values()))) for key, eps in runs]
    return SeedSummary([s.mean for _, s in per], SEEDS, len(runs), sorted({s.n for _, s in per}),
                       per, excluded=sum(s.excluded for _, s in per))


def count_text(counts):
    """[20] -> '20', [18, 20] -> '18–20'."""
    if not counts:
        return "0"
    return str(counts[0]) if len(counts) == 1 else f"{counts[0]}–{counts[-1]}"


def interval_label(s):
    """Which interval a summary (or paired difference) carries, for a table cell."""
    if s is None or s.n == 0:
        return "no data"
    if s.kind == SEEDS:
        return f"across {s.n} seeds"
    return f"over {s.n} scenarios (1 run)"


def row_interval_text(labels):
    """One row's interval label: [(scale, label)] -> the label, or each scale's if they differ."""
    distinct = {lab for _, lab in labels}
    if len(distinct) == 1:
        return labels[0][1]
    return "; ".join(f"|Tk|={sc}: {lab}" for sc, lab in labels)


def n_label(named):
    """The claims' 'n = ...' of several methods' summaries [(method, summary)]: 'n = 20 eval
    episodes' as the claims always wrote it when every summary is over scenarios; with seeds,
    each kind followed by its methods."""
    named = [(m, s) for m, s in named if s is not None]
    if all(s.kind == SCENARIOS for _, s in named):
        ns = sorted({s.n for _, s in named})
        return f"n = {', '.join(map(str, ns)) or '0'} eval episodes"
    groups = defaultdict(list)
    for m, s in named:
        key = f"{s.n} seeds" if s.kind == SEEDS else f"{s.n} eval episodes of one run"
        groups[key].append(name_of(m))
    return "n = " + "; ".join(f"{k} ({', '.join(v)})" for k, v in groups.items())


# ----------------------------------------------------------------------------------------------
# Paired differences on the shared held-out scenarios

class PairedDifference:
    """summary: Summary over per-seed mean differences (kind SEEDS) or over one run's
    per-scenario differences (kind SCENARIOS); n, mean, half, lo, hi, has_ci as a Summary;
    seeds: a's runs with a difference; scenarios: sorted distinct counts of paired scenarios
    per seed; pairing: how b was matched."""

    def __init__(self, summary, kind, seeds, scenarios, pairing):
        self.summary, self.kind, self.seeds = summary, kind, seeds
        self.scenarios, self.pairing = scenarios, pairing
        for k in ("n", "mean", "half", "lo", "hi", "sd", "has_ci"):
            setattr(self, k, getattr(summary, k))


def scenario_means(runs):
    """{episode: mean over the runs of their finite values at that episode}."""
    by_episode = defaultdict(list)
    for _, eps in runs:
        for e, v in eps.items():
            if math.isfinite(v):
                by_episode[e].append(v)
    return {e: math.fsum(v) / len(v) for e, v in by_episode.items() if v}


def difference(a, b):
    return a - b


def paired_difference(series_a, series_b, diff=difference):
    """Mean of diff(a, b) over the scenarios a and b share (by evaluation episode; the series
    are of one scale and variant), per seed of a, then across a's seeds: a PairedDifference, or
    None when no scenario is shared. b's seeds are paired with a's in sorted seed order when b
    has as many (two or more); otherwise every seed of a meets b's seed-mean per scenario."""
    runs_a, runs_b = seed_runs(series_a), seed_runs(series_b)
    if not runs_a or not runs_b:
        return None
    if len(runs_b) >= 2 and len(runs_b) == len(runs_a):
        partners = [eps for _, eps in runs_b]
        pairing = "seed by seed (sorted seed order)"
    else:
        partners = [scenario_means(runs_b)] * len(runs_a)
        pairing = "b's only run" if len(runs_b) == 1 else "b's seed-mean per scenario"
    per_seed = []
    for (_, eps), other in zip(runs_a, partners):
        d = [diff(eps[e], other[e]) for e in sorted(set(eps) & set(other))]
        d = [x for x in d if math.isfinite(x)]
        if d:
            per_seed.append(d)
    if not per_seed:
        return None
    scenarios = sorted({len(d) for d in per_seed})
    if len(runs_a) >= 2:
        s = Summary([math.fsum(d) / len(d) for d in per_seed])
        return PairedDifference(s, SEEDS, len(per_seed), scenarios, pairing)
    return PairedDifference(Summary(per_seed[0]), SCENARIOS, 1, scenarios, pairing)


# ----------------------------------------------------------------------------------------------
# Training curves over seeds

def trailing_mean(steps, prefix, e, window):
    """MA(e): the mean of the values at steps e - window + 1 .. e (by step value, so a missing
    step shortens the window instead of shifting it), or None if the window holds no step.
    steps sorted, prefix[i] the sum of the first i values."""
    lo = bisect.bisect_left(steps, e - window + 1)
    hi = bisect.bisect_right(steps, e)
    return (prefix[hi] - prefix[lo]) / (hi - lo) if hi > lo else None


def flatten_episode(curve, window=FLAT_WINDOW, span=FLAT_SPAN, tolerance=FLAT_TOLERANCE,
                    first=FLAT_FIRST):
    """The episode at which one curve {step: reward} flattens (FLATTEN_RULE), or None."""
    steps = sorted(s for s in curve if math.isfinite(curve[s]))
    prefix = [0.0]
    for s in steps:
        prefix.append(prefix[-1] + curve[s])
    for e in steps:
        if e < first:
            continue
        prev = trailing_mean(steps, prefix, e - span, window)
        if prev is None:
            continue
        change = abs(trailing_mean(steps, prefix, e, window) - prev)
        # A zero baseline has no relative change: flat only if the average is still zero.
        if (change == 0.0) if prev == 0.0 else change < tolerance * abs(prev):
            return e
    return None


def median(values):
    """Median, with None (not flat) as +inf: the median of [120, None, None] is inf."""
    v = sorted(math.inf if x is None else x for x in values)
    if not v:
        return math.nan
    mid = len(v) // 2
    return v[mid] if len(v) % 2 else (v[mid - 1] + v[mid]) / 2.0


def episode_text(e):
    return NOT_FLAT if e is None or math.isinf(e) else f"{e:g}"


def flatten_summary(episodes):
    """(median text, range text, number flat) over seeds of flatten episodes (None = not flat)."""
    if not episodes:
        return "n/a", "n/a", 0
    v = sorted(math.inf if x is None else x for x in episodes)
    flat = sum(1 for x in v if math.isfinite(x))
    span = episode_text(v[0]) if v[0] == v[-1] else \
        f"{episode_text(v[0])} – {episode_text(v[-1])}"
    return episode_text(median(episodes)), span, flat


def seed_band(curves, window):
    """(steps, mean, lo, hi): per step the mean, min and max over the curves that have it of
    each curve's moving average (window episodes)."""
    smoothed = []
    for c in curves:
        st = sorted(s for s in c if math.isfinite(c[s]))
        smoothed.append(dict(zip(st, moving_average([c[s] for s in st], window))))
    steps = sorted({s for c in smoothed for s in c})
    mean, lo, hi = [], [], []
    for s in steps:
        v = [c[s] for c in smoothed if s in c]
        mean.append(math.fsum(v) / len(v))
        lo.append(min(v))
        hi.append(max(v))
    return steps, mean, lo, hi
