"""The report's explanations: plausible reasons where claims do not reproduce, and the
ambiguities of the paper with how each is read."""
from report.methods import DRL_METHODS, name_of
from report.output import fmt_num
from report.stats import final_training_summary

PAPER_EPISODES = 400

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
    "seeds-several": "**Few training seeds.** {runs} Where a learner has several, its interval "
                     "is across them (t with n − 1 d.o.f., wide for a handful of seeds: "
                     "t(0.975, 2) = 4.30 for three); with one run it covers the evaluation scenarios "
                     "only, so a lucky or unlucky training run shifts a whole row.",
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
    keys = ["budget", "warmup", "reward", "encoder", "critic", "eval",
            "seeds-several" if data.multi_seed else "seeds", "link"]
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


DQN_STABILITY = (
    "**'DQN quickly reaches stability'.** Measured as the episode at which the smoothed "
    "reward has covered 95 % of its rise from the first to the last window; one curve each, "
    "so never better than PARTLY.")
DQN_STABILITY_SEEDS = (
    "**'DQN quickly reaches stability'.** Measured per training seed as the episode at which "
    "the smoothed reward has covered 95 % of its rise from the first to the last window; DQN "
    "is first with separate ranges when every DQN seed gets there before every seed of each "
    "other learner (both with two seeds or more), in the medians only otherwise. The flatten "
    "episodes under the convergence figure are a second, fixed-threshold measure.")
SEED_AMBIGUITIES = [
    "**Intervals of two kinds.** A learner with several training seeds carries an interval "
    "across its seeds (how much the result depends on the training run); a method run once "
    "(one seed, or a method that does not train) carries the interval over the evaluation "
    "scenarios. The claims compare them as they are, which mixes the two; the paired "
    "differences, on the same scenarios, are the like-for-like comparison.",
]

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
    DQN_STABILITY,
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


def ambiguities(multi_seed):
    """AMBIGUITIES as report.md lists them; with several training seeds, the stability line
    says how seeds are compared, and the kinds of interval are explained."""
    if not multi_seed:
        return AMBIGUITIES
    return [DQN_STABILITY_SEEDS if a == DQN_STABILITY else a for a in AMBIGUITIES] + \
        SEED_AMBIGUITIES
