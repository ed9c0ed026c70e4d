"""The paper's claims (§VI-B, §V-C), one function per claim (or per family of claims, such as
the ordering on each criterion and scale), each adding its verdict lines; CLAIMS runs them in
the order report.md lists them."""
import math
from collections import defaultdict

from report.claim_context import ClaimContext, ordering_pairs, pair_label, s_text
from report.claims_sharing import decay_gap, duplicates, less_communication
from report.methods import (CLAIM_LABEL, CRITERIA, DRL_METHODS,
                            PAPER_METHODS, PAPER_ORDER, PAPER_SCALES, name_of)
from report.output import fmt_ci
from report.stats import (APPROX, HOLDS, MEANS, NOT_REPRODUCED, NOT_RUN, NOTRUN, PARTLY,
                          REPRODUCED, REV, REV_MEANS, STATUS_MARK, STATUS_TEXT, TIE,
                          combine, compare, compare_approx, final_training_summary, mean_curve,
                          plateau_episode, ratio_ci, verdict_of)
from report.seeds import median, n_label

# The paper's numbers and how its words are read
PAPER_REWARD_170 = {"couav-pro": 2.05, "sac": 2.11, "masac": 1.69, "dqn": 1.60}
APPROACH_TOLERANCE = 0.05  # "approaches SAC": within 5 % of SAC's mean, or overlapping CIs
AROUND_60_BAND = (0.5, 0.7)  # "task collection rates around 60 %": 60 +- 10 points


# ----------------------------------------------------------------------------------------------
# 1. The ordering on the six criteria, per criterion and scale

def ordering_at(ctx, metric, hb, scale):
    """The claim line of the ordering on one criterion at one scale; returns its verdict."""
    data = ctx.data
    statuses = []
    groups = defaultdict(list)
    for a, b, approx in ordering_pairs():
        sa, sb = data.summary(a, scale, metric), data.summary(b, scale, metric)
        st = (compare_approx if approx else compare)(sa, sb, hb)
        statuses.append(st)
        groups[st].append(pair_label(a, b, approx))
        ctx.pair_tables[metric][(a, b, scale)] = st
    v = verdict_of(statuses)
    if all(data.summary(m, scale, metric) is None for m in PAPER_ORDER):
        v = NOTRUN
    chain = " · ".join(s_text(m, data.summary(m, scale, metric)) for m in PAPER_ORDER)
    parts = []
    for st in (HOLDS, APPROX, MEANS, TIE, REV_MEANS, REV, NOT_RUN):
        if groups[st]:
            parts.append(f"{STATUS_TEXT[st]}: {', '.join(groups[st])}")
    direction = "higher is better" if hb else "lower is better"
    ns = n_label([(m, data.summary(m, scale, metric)) for m in PAPER_ORDER])
    ctx.claims.add(v, f"ordering/{metric}/{scale}",
                   f"SAC ≳ CoUAV-Pro > MASAC > DQN > GA > RND on {CLAIM_LABEL[metric]} "
                   f"({direction}) at |Tk| = {scale}: {chain} ({ns}). " + "; ".join(parts) +
                   ".")
    if v in (NOT_REPRODUCED, PARTLY):
        ctx.reasons.add("ordering")
    return v


def ordering(ctx):
    per_criterion = {}
    for metric, label, hb in CRITERIA:
        ctx.pair_tables[metric] = {}
        scale_verdicts = [ordering_at(ctx, metric, hb, scale) for scale in ctx.scales]
        per_criterion[metric] = combine(scale_verdicts)
    for metric, label, hb in CRITERIA:
        ctx.claims.add(per_criterion[metric], f"ordering/{metric}",
                       f"the ordering on {CLAIM_LABEL[metric]}, over the scales run "
                       f"({', '.join(map(str, ctx.scales)) or 'none'}).")
    ctx.claims.add(combine(per_criterion.values()), "ordering",
                   "the ordering on all six criteria at all scales run (paper: 'outperforming "
                   "DQN, MASAC, GA and RND in terms of all six criteria').")
    missing_scales = [s for s in PAPER_SCALES if s not in ctx.scales]
    if missing_scales:
        ctx.notes.append(f"Scales not run: {', '.join(map(str, missing_scales))}.")


# ----------------------------------------------------------------------------------------------
# 2. CoUAV-Pro approaches SAC (criterion by criterion)

def approaches_sac(ctx):
    for metric, label, hb in CRITERIA:
        statuses, parts = [], []
        for scale in ctx.scales:
            a = ctx.data.summary("couav-pro", scale, metric)
            b = ctx.data.summary("sac", scale, metric)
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
        ctx.claims.add(v, f"approaches-sac/{metric}",
                       f"CoUAV-Pro approaches SAC on {CLAIM_LABEL[metric]} (within "
                       f"{APPROACH_TOLERANCE * 100:.0f} % of SAC's mean or overlapping CIs): "
                       + "; ".join(parts) + ".")
        if v != REPRODUCED and v != NOTRUN:
            ctx.reasons.add("approach")


# ----------------------------------------------------------------------------------------------
# 3. |Tk| = 170 rewards as ratios to SAC, training (the paper's number) and evaluation

def ratio_parts(summ):
    """(statuses, parts, ratios) of CoUAV-Pro's, MASAC's and DQN's reward ratios to SAC."""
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
    return statuses, parts, ratios


def ratio170_from(ctx, source):
    data = ctx.data
    if source == "train":
        summ = {m: final_training_summary(data, m, 170)[0] for m in DRL_METHODS}
        what = ("final training window (last max(10, 10 %) episodes of the training curve; "
                "successive episodes are autocorrelated, so this CI is optimistic)")
        if data.multi_seed:
            what = ("final training window (last max(10, 10 %) episodes of each training run; "
                    "with several runs the mean over them and the CI across them, with one the "
                    "CI over its autocorrelated episodes, which is optimistic)")
    else:
        summ = {m: data.summary(m, 170, "average_reward") for m in DRL_METHODS}
        what = "evaluation episodes" + (", CIs across training seeds where several"
                                        if data.multi_seed else "")
    if not summ["sac"] or summ["sac"].n == 0:
        ctx.claims.add(NOTRUN, f"ratio170/{source}",
                       f"|Tk| = 170 average rewards relative to SAC ({what}): SAC not run at "
                       "170.")
        return
    if summ["sac"].mean <= 0:
        ctx.claims.add(NOT_REPRODUCED, f"ratio170/{source}",
                       f"|Tk| = 170 average rewards relative to SAC ({what}): SAC's mean "
                       f"reward {fmt_ci(summ['sac'])} is not positive, so the ratios cannot be "
                       "compared.")
        return
    statuses, parts, ratios = ratio_parts(summ)
    v = verdict_of(statuses)
    if v == PARTLY:
        # Qualitative pattern: CoUAV-Pro closest to SAC, then MASAC, then DQN, all below SAC.
        rs = [ratios.get(m) for m in ("couav-pro", "masac", "dqn")]
        known = [r for r in rs if r is not None]
        pattern = (len(known) >= 2 and all(x > y for x, y in zip(known, known[1:]))
                   and all(r < 1.0 for r in known))
        if not pattern:
            v = NOT_REPRODUCED
    ctx.claims.add(v, f"ratio170/{source}",
                   f"|Tk| = 170 average reward relative to SAC ({what}); SAC "
                   f"{fmt_ci(summ['sac'])} (paper 2.11): " + "; ".join(parts) + ". REPRODUCED "
                   "= every paper ratio inside our 95 % CI of the ratio (delta method); PARTLY "
                   "= outside, but the pattern CoUAV-Pro > MASAC > DQN, all below SAC, holds in "
                   "the means.")
    if v != REPRODUCED and v != NOTRUN:
        ctx.reasons.add("ratio")


def ratio170(ctx):
    for source in ("train", "eval"):
        ratio170_from(ctx, source)


# ----------------------------------------------------------------------------------------------
# 4. Reward and collection rate fall as |Tk| grows

def falls_with_scale(ctx, metric, who, cid):
    statuses, parts = [], []
    for m in who:
        seq = [(sc, ctx.data.summary(m, sc, metric)) for sc in ctx.scales]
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
    ctx.claims.add(verdict_of(statuses), cid,
                   f"the {label} decreases as |Tk| grows (eval): " + "; ".join(parts) + ".")


def reward_falls_with_scale(ctx):
    falls_with_scale(ctx, "average_reward", DRL_METHODS, "reward-falls-with-scale")


def collection_falls_with_scale(ctx):
    falls_with_scale(ctx, "collection_rate", PAPER_METHODS, "collection-falls-with-scale")


# ----------------------------------------------------------------------------------------------
# 5. SAC has the highest collection rate; MASAC and DQN collect about 60 %, MASAC > DQN

def sac_highest_collection(ctx):
    statuses, parts = [], []
    others = [x for x in PAPER_METHODS if x != "sac"]
    for scale in ctx.scales:
        sac = ctx.data.summary("sac", scale, "collection_rate")
        sts = [compare(sac, ctx.data.summary(m, scale, "collection_rate"), True) for m in others]
        statuses.extend(sts)
        worst = [name_of(m) for m, st in zip(others, sts) if st in (REV, REV_MEANS, TIE)]
        parts.append(f"|Tk|={scale}: SAC {fmt_ci(sac)}" +
                     (f", not above {', '.join(worst)}" if worst else ""))
    ctx.claims.add(verdict_of(statuses), "sac-highest-collection",
                   "SAC has the highest task collection rate: " + "; ".join(parts) + ".")


def around_60(s):
    """HOLDS if the mean is in the band, REV_MEANS if only the CI reaches it, else REV."""
    lo, hi = AROUND_60_BAND
    if lo <= s.mean <= hi:
        return HOLDS
    if s.hi >= lo and s.lo <= hi:
        return REV_MEANS
    return REV


def masac_dqn_around_60(ctx):
    data = ctx.data
    statuses, parts = [], []
    for scale in ctx.scales:
        band = []
        for m in ("masac", "dqn"):
            s = data.summary(m, scale, "collection_rate")
            if not s:
                statuses.append(NOT_RUN)
                continue
            st = around_60(s)
            statuses.append(st)
            band.append(f"{name_of(m)} {'inside' if st == HOLDS else 'outside'} 50–70 %")
        st = compare(data.summary("masac", scale, "collection_rate"),
                     data.summary("dqn", scale, "collection_rate"), True)
        statuses.append(st)
        masac = fmt_ci(data.summary("masac", scale, "collection_rate"))
        parts.append(f"|Tk|={scale}: MASAC {masac}"
                     f", DQN {fmt_ci(data.summary('dqn', scale, 'collection_rate'))} ("
                     f"{', '.join(band)}), MASAC > DQN {STATUS_TEXT[st]}")
    ctx.claims.add(verdict_of(statuses), "masac-dqn-around-60",
                   "MASAC and DQN collect 'around 60 %' (read as 50–70 %), MASAC above DQN: " +
                   "; ".join(parts) + ".")


# ----------------------------------------------------------------------------------------------
# 6. Processing time: CoUAV-Pro and SAC slightly longer than MASAC and DQN; GA shorter

def processing_time_text(ctx):
    statuses, parts = [], []
    for scale in ctx.scales:
        sts = []
        for a, b in (("couav-pro", "masac"), ("couav-pro", "dqn"), ("sac", "masac"),
                     ("sac", "dqn"), ("couav-pro", "ga"), ("sac", "ga")):
            st = compare(ctx.data.summary(a, scale, "processing_time_s"),
                         ctx.data.summary(b, scale, "processing_time_s"), True)
            sts.append(f"{name_of(a)} longer than {name_of(b)}: {STATUS_MARK[st]}")
            statuses.append(st)
        parts.append(f"|Tk|={scale}: " + ", ".join(sts))
    ctx.claims.add(verdict_of(statuses), "processing-time-text",
                   "the paper's text on Fig. (delay): CoUAV-Pro and SAC take slightly longer "
                   "than the other RL methods, GA returns sooner (this contradicts 'lower is "
                   "better' in the ordering claim; see Ambiguities): " + "; ".join(parts) + ".")


# ----------------------------------------------------------------------------------------------
# 7. Energy: SAC lowest, CoUAV-Pro next, GA and RND above every DRL method

def energy_text(ctx):
    statuses, parts = [], []
    for scale in ctx.scales:
        e = {m: ctx.data.summary(m, scale, "energy_per_uav_j") for m in PAPER_METHODS}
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
    ctx.claims.add(verdict_of(statuses), "energy-text",
                   "the paper's text on Fig. (energy): SAC lowest, closely followed by "
                   "CoUAV-Pro; GA and RND higher than the RL methods ('minimal variation' among "
                   "the RL methods is shown as the spread, not judged): " + "; ".join(parts) +
                   ".")


# ----------------------------------------------------------------------------------------------
# 8. DQN 'quickly reaches stability'

def dqn_stabilises_first(ctx):
    if ctx.data.multi_seed:
        dqn_stabilises_first_seeds(ctx)
        return
    statuses, parts = [], []
    for scale in ctx.data.scales():
        eps = {}
        for m in DRL_METHODS:
            curves = ctx.data.reward_curve(m, scale)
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
    ctx.claims.add(verdict_of(statuses), "dqn-stabilises-first",
                   "DQN 'quickly reaches stability': training episode at which the smoothed "
                   "reward has covered 95 % of its rise to the final window: " +
                   ("; ".join(parts) or "no training curves") +
                   ". One curve per method, no CI: at best PARTLY (means only).")


def stability_status(dqn, other):
    """DQN earlier than another learner? Lists of per-seed plateau episodes; separate ranges
    (every DQN seed before every seed of the other) count only with two seeds or more each."""
    both = len(dqn) >= 2 and len(other) >= 2
    if both and max(dqn) < min(other):
        return HOLDS
    if both and max(other) < min(dqn):
        return REV
    md, mo = median(dqn), median(other)
    return MEANS if md < mo else TIE if md == mo else REV_MEANS


def dqn_stabilises_first_seeds(ctx):
    """The stability claim with several training seeds: each seed's plateau episode."""
    statuses, parts = [], []
    for scale in ctx.data.scales():
        eps = {}
        for m in DRL_METHODS:
            e = [plateau_episode(c) for c in ctx.data.reward_curve(m, scale)]
            e = [x for x in e if x is not None]
            if e:
                eps[m] = e
        if "dqn" not in eps or len(eps) < 2:
            statuses.append(NOT_RUN)
            continue
        sts = [stability_status(eps["dqn"], e) for m, e in eps.items() if m != "dqn"]
        statuses.extend(sts)
        parts.append(f"|Tk|={scale}: " + ", ".join(
            f"{name_of(m)} {median(e):g} ({min(e)}–{max(e)}, {len(e)} seed(s))"
            for m, e in eps.items()) + " (DQN first: " +
            ", ".join(STATUS_MARK[x] for x in sts) + ")")
    ctx.claims.add(verdict_of(statuses), "dqn-stabilises-first",
                   "DQN 'quickly reaches stability': per training seed, the training episode at "
                   "which the smoothed reward has covered 95 % of its rise to the final window; "
                   "median (range, seeds): " + ("; ".join(parts) or "no training curves") +
                   ". DQN first with separate ranges when every DQN seed is earlier than every "
                   "seed of the other learner (two seeds or more each), in the medians "
                   "otherwise.")


# ----------------------------------------------------------------------------------------------
# The registry: the claims in the order report.md lists them

CLAIMS = [ordering, approaches_sac, ratio170, reward_falls_with_scale,
          collection_falls_with_scale, sac_highest_collection, masac_dqn_around_60,
          processing_time_text, energy_text, dqn_stabilises_first, duplicates,
          less_communication, decay_gap]


def build_claims(data, claims, notes):
    """Runs every claim of CLAIMS; returns (pairwise table of the ordering, reasons to
    explain)."""
    ctx = ClaimContext(data, claims, notes)
    if not data.methods_known:
        claims.add(NOTRUN, "methods", "no claim is assessed: without methods.csv the report "
                                      "does not know which method is which.")
        return ctx.pair_tables, ctx.reasons
    for claim in CLAIMS:
        claim(ctx)
    return ctx.pair_tables, ctx.reasons
