"""Statistics: Student's t quantile without scipy, means with 95 % confidence intervals, the
ratio of two means, comparisons of two summaries and the verdicts built from them, and the
smoothing and plateau of training curves. Everything about training seeds (intervals across
seeds, paired differences, where curves flatten) is in report.seeds."""
import math

import numpy as np


# ----------------------------------------------------------------------------------------------
# Student's t quantile without scipy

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


# ----------------------------------------------------------------------------------------------
# Training curves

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


def final_window(curve):
    """Rewards of the last max(10, 10 %) training episodes of one curve."""
    steps = sorted(curve)
    w = min(len(steps), max(10, int(math.ceil(0.1 * len(steps)))))
    return [curve[s] for s in steps[-w:]], w


def final_training_summary(data, method, scale):
    """(Summary, windows, lengths) of the reward at the end of training: with several training
    runs, over each run's mean of its final window (the interval is across runs, as every
    interval over seeds); with one, over its final-window episodes (autocorrelated, so that
    interval is optimistic). (None, [], []) without curves."""
    vals, windows, lengths, run_means = [], [], [], []
    for c in data.reward_curve(method, scale):
        if not c:
            continue
        v, w = final_window(c)
        vals.extend(v)
        windows.append(w)
        lengths.append(max(c) + 1)
        run_means.append(math.fsum(v) / len(v))
    if not vals:
        return None, [], []
    return Summary(run_means if len(run_means) >= 2 else vals), windows, lengths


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
