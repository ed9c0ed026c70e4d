"""What the report compares: the methods (lists, display names, colours, sort order), the
scales and the paper's six criteria with the labels of every metric. Every other module
imports them from here.

The methods themselves are not listed here: `couav experiment` writes them into the results
folder (methods.csv: name, label, learner or planner, distributed or central, one of the
paper's methods or not, in couav's order), and use_methods() fills the lists below from it
before anything reads them."""

# The paper's claimed ordering, best first: SAC >~ CoUAV-Pro > MASAC > DQN > GA > RND (§VI-B).
# A claim of the paper, not a list of methods.
PAPER_ORDER = ["sac", "couav-pro", "masac", "dqn", "ga", "rnd"]
REFERENCE = "alns"  # the §IV objective's planner the claims compare against
PAPER_SCALES = [110, 150, 170]

# Filled in place by use_methods() (modules import the objects, so they are never rebound).
KNOWN_METHODS = []    # every method of methods.csv, in couav's order (the sort order)
PAPER_METHODS = []    # the paper's methods (plotting order)
DRL_METHODS = []      # the learners
CENTRAL_METHODS = []  # one central agent (not one per station)
NAMES = {}            # name -> label
COLOURS = {"couav-pro": "tab:red", "sac": "tab:blue", "masac": "tab:orange", "dqn": "tab:green",
           "ga": "tab:purple", "rnd": "tab:gray", "alns": "black", "alns-reward": "tab:olive",
           "greedy": "tab:brown"}

# (metric, label, higher is better). Direction from the paper's text (§VI-B): it calls lower
# processing time ("not only achieves lower task processing times") and lower energy ("SAC
# exhibits the lowest energy consumption ... GA and RND have higher energy") better.
CRITERIA = [
    ("average_reward", "Average reward", True),
    ("collection_rate", "Task collection rate", True),
    ("completion_rate", "Task completion rate", True),
    ("processing_time_s", "Average task processing time (s)", False),
    ("energy_per_uav_j", "Average energy per UAV (J)", False),
    ("uav_utilisation", "UAV utilisation rate", True),
]
CRITERION_LABEL = {m: lab for m, lab, _ in CRITERIA}
METRIC_LABEL = {
    "tasks_collected": "Tasks collected", "tasks_completed": "Tasks completed",
    "duplicate_visits": "Duplicate visits per round", "encounters": "U2U encounters per round",
    "satellite_messages": "Satellite messages per round",
    "satellite_bytes": "Satellite bytes per round",
    "satellite_cost": "Satellite cost per round (cost units)",
    "satellite_lost": "Satellite messages lost per round", "steps": "Steps per round",
    "decisions": "Decisions per round", "objective": "§IV objective",
    "total_reward": "Total reward (all stations)", "missed_steps": "Missed station-steps",
    "missed_decisions": "Missed decisions", "late_decisions": "Late decisions (live clock)",
    "overrun_steps": "Overrun steps (live clock)",
    "late_link_responses": "Link answers after their episode (live clock)",
    "contact_probability": "Contact probability p",
    "decay_gap_measured": "Decay gap, measured", "decay_gap_expected": "Decay gap E(ΔV), expected",
}
CLAIM_LABEL = {"average_reward": "average reward", "collection_rate": "task collection rate",
               "completion_rate": "task completion rate",
               "processing_time_s": "task processing time", "energy_per_uav_j": "energy per UAV",
               "uav_utilisation": "UAV utilisation"}
METRIC_ORDER = [m for m, _, _ in CRITERIA] + [
    "tasks_collected", "tasks_completed", "duplicate_visits", "encounters", "satellite_messages",
    "satellite_bytes", "satellite_cost", "satellite_lost", "steps", "decisions", "objective",
    "total_reward", "missed_steps", "missed_decisions", "late_decisions", "overrun_steps",
    "late_link_responses",
    "contact_probability",
    "decay_gap_measured", "decay_gap_expected"]
COMM_METRICS = [("duplicate_visits", "Duplicate visits per round"),
                ("satellite_messages", "Satellite messages per round"),
                ("satellite_bytes", "Satellite bytes per round"),
                ("satellite_cost", "Satellite cost per round (cost units)")]


def use_methods(rows):
    """Fills the method lists from methods.csv's rows (dicts with name, label, learns,
    distributed, in_paper), in their order."""
    for target in (KNOWN_METHODS, PAPER_METHODS, DRL_METHODS, CENTRAL_METHODS):
        target.clear()
    NAMES.clear()
    for r in rows:
        m = norm_method(r["name"])
        KNOWN_METHODS.append(m)
        NAMES[m] = r["label"]
        if r["in_paper"]:
            PAPER_METHODS.append(m)
        if r["learns"]:
            DRL_METHODS.append(m)
        if not r["distributed"]:
            CENTRAL_METHODS.append(m)


def name_of(method):
    return NAMES.get(method, method)


def norm_method(text):
    """couav_pro, CoUAV-Pro, couav-pro -> couav-pro."""
    return text.strip().lower().replace("_", "-").replace(" ", "-")


def method_sort_key(m):
    return (KNOWN_METHODS.index(m) if m in KNOWN_METHODS else len(KNOWN_METHODS), m)
