"""The report's "Beyond the paper" section: communication, performance vs link cost,
degradation under link profiles and loss, the decay gap, and the gaps to ALNS and to the MILP
optimum."""
import math
from collections import defaultdict

from report.figures import PROFILE_ORDER, reference_variant
from report.methods import DRL_METHODS, REFERENCE, method_sort_key, name_of, norm_method
from report.output import fmt_ci, md_table
from report.seeds import SEEDS, count_text, paired_difference, seed_summary
from report.stats import Summary


def section_beyond(data, figs):
    out = ["## Beyond the paper", ""]
    out += communication_lines(data, figs)
    out += tradeoff_lines(data, figs)
    out += degradation_lines(data, figs)
    out += decay_gap_lines(data)
    out += alns_gap_lines(data)
    out += milp_gap_lines(data)
    return out


def communication_lines(data, figs):
    scales = data.scales("eval")
    methods = data.methods("eval")
    out = []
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
    return out


def tradeoff_lines(data, figs):
    out = []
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
    return out


def degradation_lines(data, figs):
    out = []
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
    return out


def decay_gap_lines(data):
    scales = data.scales("eval")
    out = []
    out.append("### Decay gap: expected E(ΔV) (§V-C) next to measured")
    out.append("")
    rows = []
    for sc in scales:
        for v in data.variants("couav-pro", sc):
            e = data.summary("couav-pro", sc, "decay_gap_expected", v)
            mm = data.summary("couav-pro", sc, "decay_gap_measured", v)
            p = data.summary("couav-pro", sc, "contact_probability", v)
            if e or mm:
                n = str(mm.n if mm else 0)
                rows.append([sc, v, fmt_ci(p), fmt_ci(e), fmt_ci(mm),
                             f"{n} seeds" if mm and mm.kind == SEEDS else n])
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
    return out


def alns_gap_lines(data):
    scales = data.scales("eval")
    methods = data.methods("eval")
    out = []
    out.append("### Gap to the classical reference (ALNS) at full scale")
    out.append("")
    rows = []
    for m in methods:
        if m == REFERENCE:
            continue
        cells = []
        for sc in scales:
            cells.append(alns_gap_cell(data.series(m, sc, "objective"),
                                       data.series(REFERENCE, sc, "objective")))
        if any(c != "not run" for c in cells):
            rows.append([name_of(m)] + cells)
    if rows:
        pairing = ("paired by evaluation episode, the same held-out scenario; with several "
                   "training seeds the mean over the seeds of each seed's mean gap ± the 95 % t "
                   "interval across the seeds" if data.multi_seed else
                   "paired by seed and episode")
        out.append("Gap = 100 (objective_ALNS − objective) / |objective_ALNS| per evaluation "
                   f"scenario ({pairing}), mean ± 95 % CI; positive = worse than "
                   "ALNS. The objective is §IV's Σ v_m − α ΣE_flight − β ΣE_process.")
        out.append("")
        out += md_table(["method"] + [f"|Tk|={s}" for s in scales], rows)
    else:
        out.append("ALNS not run (or no objective metric): no gaps to the reference.")
    out.append("")
    return out


def gap_percent(objective, reference):
    return 100.0 * (reference - objective) / abs(reference) if reference != 0 else math.nan


def alns_gap_cell(mine, ref):
    """One method's gap to ALNS at one scale: paired per scenario (report.seeds), or the gap of
    the means when fewer than two scenarios (or seeds) pair."""
    if not ref or not mine:
        return "not run"
    d = paired_difference(mine, ref, gap_percent)
    if d is not None and d.n >= 2:
        if d.kind == SEEDS:
            return (f"{fmt_ci(d.summary)} % (paired, {d.n} seeds, {count_text(d.scenarios)} "
                    "scenarios)")
        return f"{fmt_ci(d.summary)} % (paired, n={d.n})"
    a, b = seed_summary(mine), seed_summary(ref)
    return f"{100.0 * (b.mean - a.mean) / abs(b.mean):.2f} % (of means)" if b.mean else "n/a"


GAP_TRAINING_LABEL = {"none": "— (planner)", "in-distribution": "small instances",
                      "transfer": "a larger scale (transfer)"}


def milp_gap_lines(data):
    out = []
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
            # Before the training column, learners in gaps.csv were always the ones trained at
            # the plan's smallest scale: transfer.
            training = r.get("training") or (
                "transfer" if norm_method(r["method"]) in DRL_METHODS else "none")
            groups[(r["tasks"], r["uavs"], norm_method(r["method"]), training)].append(r)
            if r["optimum"] and math.isfinite(r["gap_percent"]):
                expect = 100.0 * (r["optimum"] - r["objective"]) / abs(r["optimum"])
                if abs(expect - r["gap_percent"]) > 1e-6 * max(1.0, abs(expect)) + 1e-6:
                    inconsistent += 1
        rows = []
        order = {"none": 0, "in-distribution": 1, "transfer": 2}
        for (tasks, uavs, m, training), rs in sorted(
                groups.items(), key=lambda x: (x[0][0], x[0][1], order.get(x[0][3], 3),
                                               method_sort_key(x[0][2]))):
            s = Summary([r["gap_percent"] for r in rs])
            at_opt = sum(1 for r in rs if abs(r["gap_percent"]) <= 1e-6)
            runs = len({r.get("unit") or "" for r in rs})
            rows.append([tasks, uavs, name_of(m), GAP_TRAINING_LABEL.get(training, training),
                         f"{fmt_ci(s)} %", s.n, runs, at_opt])
        out += md_table(["tasks", "UAVs", "method", "trained on", "gap to optimum",
                         "rows (instances × runs)", "training runs", "at optimum"], rows)
        if any(k[3] == "transfer" for k in groups):
            out.append("")
            out.append("Rows *trained on* a larger scale measure **transfer**: networks trained "
                       "at |Tk| ≥ 110 with 16 UAVs and a 55 kJ battery act on 12-task, 4-UAV, "
                       "35 kJ instances whose features lie outside anything seen in training. "
                       "The in-distribution rows, trained on the small instances' own "
                       "distribution, measure the learners' quality against the optimum.")
        if inconsistent:
            out.append("")
            out.append(f"{inconsistent} row(s) of gaps.csv have gap_percent different from "
                       "100 (optimum − objective)/optimum; the file's gap_percent is shown.")
    out.append("")
    return out
