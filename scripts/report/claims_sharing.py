"""The paper's claims about sharing and communication (§VI-B, §V-C): no duplicate visits for the
centralised methods and fewer for CoUAV-Pro than MASAC, less communication than SAC, and the
expected decay gap against the measured one. Each function adds its verdict line."""
from report.methods import CENTRAL_METHODS, name_of
from report.output import fmt_ci
from report.seeds import SEEDS, seed_summary
from report.stats import (HOLDS, NOT_REPRODUCED, NOT_RUN, REPRODUCED, REV, STATUS_TEXT, combine,
                          compare, verdict_of)


# ----------------------------------------------------------------------------------------------
# 9. Duplicate visits: none for centralised methods; CoUAV-Pro fewer than MASAC

def duplicates(ctx):
    data = ctx.data
    statuses, parts = [], []
    if "duplicate_visits" in data.metrics_present():
        for scale in ctx.scales:
            for m in CENTRAL_METHODS:
                vals = list(data.series(m, scale, "duplicate_visits").values())
                if not vals:
                    statuses.append(NOT_RUN)
                    continue
                statuses.append(HOLDS if max(vals) == 0 else REV)
                if max(vals) != 0:
                    s = seed_summary(data.series(m, scale, "duplicate_visits"))
                    parts.append(f"|Tk|={scale}: {name_of(m)} has duplicate visits {fmt_ci(s)}")
            a = data.summary("couav-pro", scale, "duplicate_visits")
            b = data.summary("masac", scale, "duplicate_visits")
            st = compare(a, b, False)
            statuses.append(st)
            parts.append(f"|Tk|={scale}: CoUAV-Pro {fmt_ci(a)} vs MASAC {fmt_ci(b)} "
                         f"({STATUS_TEXT[st]})")
    ctx.claims.add(verdict_of(statuses), "duplicates",
                   "centralised methods never visit a task twice, and CoUAV-Pro's sharing "
                   "avoids redundant assignments compared with MASAC (fewer duplicate visits): "
                   + ("; ".join(parts) or "duplicate_visits not in metrics.csv") + ".")


# ----------------------------------------------------------------------------------------------
# 10. Less communication than the centralised SAC

def less_communication(ctx):
    statuses, parts = [], []
    if "satellite_messages" in ctx.data.metrics_present():
        for scale in ctx.scales:
            for metric in ("satellite_messages", "satellite_bytes"):
                a = ctx.data.summary("couav-pro", scale, metric)
                b = ctx.data.summary("sac", scale, metric)
                st = compare(a, b, False)
                statuses.append(st)
                parts.append(f"|Tk|={scale} {metric}: CoUAV-Pro {fmt_ci(a)} vs SAC {fmt_ci(b)}"
                             f" ({STATUS_TEXT[st]})")
    ctx.claims.add(verdict_of(statuses), "less-communication",
                   "CoUAV-Pro 'significantly reduces the frequency of communication' compared "
                   "with the centralised SAC (satellite messages and bytes per round): " +
                   ("; ".join(parts) or "satellite metrics not in metrics.csv") + ".")


# ----------------------------------------------------------------------------------------------
# 11. §V-C: the expected decay gap E(ΔV) against the measured one

def decay_gap(ctx):
    statuses, parts = [], []
    for scale in ctx.scales:
        for v in ctx.data.variants("couav-pro", scale):
            meas = ctx.data.series("couav-pro", scale, "decay_gap_measured", v)
            exp_ = ctx.data.series("couav-pro", scale, "decay_gap_expected", v)
            keys = sorted(set(meas) & set(exp_))
            if len(keys) < 2:
                continue
            # Keys are (unit, seed, episode): seed_summary takes the interval across seeds
            # where the variant has several, over the rounds otherwise.
            d = seed_summary({k: meas[k] - exp_[k] for k in keys})
            # Equal to rounding (a zero-width interval around 1e-16) counts as agreement.
            inside = d.has_ci and d.lo - 1e-9 <= 0.0 <= d.hi + 1e-9
            statuses.append(REPRODUCED if inside else NOT_REPRODUCED)
            seeds = f", {d.n} seeds" if d.kind == SEEDS else ""
            parts.append(f"|Tk|={scale} {v}: measured "
                         f"{fmt_ci(seed_summary({k: meas[k] for k in keys}))}, expected "
                         f"{fmt_ci(seed_summary({k: exp_[k] for k in keys}))}, difference "
                         f"{fmt_ci(d)}{seeds} ({'agrees' if inside else 'differs'})")
    ctx.claims.add(combine(statuses), "decay-gap",
                   "§V-C's expected decay gap E(ΔV) predicts the measured one, per CoUAV-Pro "
                   "variant (agrees where the 95 % CI of the per-round difference measured − "
                   "expected contains 0; REPRODUCED if every variant agrees, PARTLY if some "
                   "do): " + ("; ".join(parts) or "no CoUAV-Pro rounds with both values") + ".")
