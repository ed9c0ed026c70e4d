"""The figures: convergence, overall performance, communication, performance vs link use and
degradation under link profiles and loss (matplotlib, Agg backend)."""
import io
import math
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from report.inputs import parse_variant  # noqa: E402
from report.methods import (COLOURS, COMM_METRICS, CRITERIA, DRL_METHODS,  # noqa: E402
                            KNOWN_METHODS, PAPER_METHODS, PAPER_SCALES, name_of)
from report.output import write_atomically  # noqa: E402
from report.seeds import seed_band  # noqa: E402
from report.stats import mean_curve, moving_average, smoothing_window  # noqa: E402


def save_figure(fig, path):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    write_atomically(path, buf.getvalue())


def plot_one_run(ax, m, curves):
    """A learner with one run (or a folder without seeds): raw curve faint, moving average."""
    for c in curves:
        st = sorted(c)
        ax.plot(st, [c[s] for s in st], color=COLOURS[m], alpha=0.18, linewidth=0.7)
    steps, ys = mean_curve(curves)
    w = smoothing_window(len(steps))
    ax.plot(steps, moving_average(ys, w), color=COLOURS[m], linewidth=1.8,
            label=f"{name_of(m)} (MA {w})")


def plot_seeds(ax, m, curves):
    """A learner with several seeds: the mean over seeds of each seed's moving average, and
    the min-max band of those moving averages."""
    w = smoothing_window(len(mean_curve(curves)[0]))
    steps, mean, lo, hi = seed_band(curves, w)
    ax.fill_between(steps, lo, hi, color=COLOURS[m], alpha=0.2, linewidth=0)
    ax.plot(steps, mean, color=COLOURS[m], linewidth=1.8,
            label=f"{name_of(m)} ({len(curves)} seeds, MA {w})")


def figure_convergence(data, path):
    scales = data.scales() or PAPER_SCALES
    fig, axes = plt.subplots(1, len(scales), figsize=(5.2 * len(scales), 4.0), squeeze=False)
    drawn, banded = False, False
    for ax, scale in zip(axes[0], scales):
        missing = []
        for m in DRL_METHODS:
            curves = [c for c in data.reward_curve(m, scale) if c]
            if not curves:
                missing.append(name_of(m))
                continue
            if len(curves) >= 2 and data.multi_seed:
                plot_seeds(ax, m, curves)
                banded = True
            else:
                plot_one_run(ax, m, curves)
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
    if banded:
        fig.suptitle("Convergence of the DRL methods (solid: mean over training seeds of the "
                     "moving average; band: min–max over seeds; one run: raw faint)")
    else:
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
    whiskers = ("95 % CI across training seeds, or over the scenarios of a single run"
                if data.multi_seed else "95 % CI")
    fig.suptitle(f"Overall performance, evaluation episodes (bars: mean; whiskers: {whiskers}; "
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
