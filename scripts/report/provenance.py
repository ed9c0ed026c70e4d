"""The Provenance subsection of report.md, from timeline.csv (written by `couav experiment`
from the metrics collector's run events; docs/SERVICES.md, "Provenance"): how each run was
started (commit, version, configuration fingerprint, security mode, clock) and everything that
changed while it ran (impairment changes at the step they took effect, netem settings, faults,
stations falling silent, notes, stops). A folder from before timeline.csv says so."""
from collections import Counter

from report.inputs import read_table
from report.output import md_table

TIMELINE_COLUMNS = [("run_id", str), ("unit", str), ("method", str), ("scale", int),
                    ("variant", str), ("seed", int), ("phase", str), ("episode", int),
                    ("step", int), ("source", str), ("kind", str), ("detail", str),
                    ("facts", str)]
# The start facts summarised across the runs (each run's are in timeline.csv).
SUMMARY_FACTS = ("commit", "version", "security", "clock", "config_fingerprint")
MAX_EVENTS_LISTED = 40


def read_timeline(folder):
    return read_table(folder, "timeline.csv", TIMELINE_COLUMNS)


def facts_of(cell):
    out = {}
    for part in (cell or "").split("; "):
        key, sep, value = part.partition("=")
        if sep:
            out[key] = value
    return out


def provenance_lines(timeline):
    out = ["### Provenance (timeline.csv)", ""]
    if timeline.status == "missing":
        out += ["timeline.csv: not found (results from before run provenance was recorded).", ""]
        return out
    if timeline.status != "ok":
        out += [f"timeline.csv: unusable ({timeline.reason}).", ""]
        return out
    starts = [r for r in timeline.rows if r["kind"] == "start"]
    runs = {r["unit"] + "/" + str(r["seed"]) for r in timeline.rows}
    started = {r["unit"] + "/" + str(r["seed"]) for r in starts}
    out.append(f"{len(runs)} run(s) in timeline.csv, {len(started)} with their start recorded.")
    out.append("")
    rows = []
    for key in SUMMARY_FACTS:
        values = Counter(facts_of(r["facts"]).get(key, "(not recorded)") for r in starts)
        rows.append([key, ", ".join(f"{v} ({n} runs)" if len(values) > 1 else v
                                    for v, n in sorted(values.items()))])
    if starts:
        out += md_table(["fact", "value at the start of every run"], rows)
        out.append("")
    live = [r for r in starts if facts_of(r["facts"]).get("clock") == "wall"]
    if live:
        out += [f"**{len(live)} run(s) on the live clock** (world.wall_clock_speedup > 0): their "
                "results depend on real timing, are not reproducible, and are not comparable "
                "with lockstep runs as one kind (docs/EXPERIMENTS.md, \"Latency: simulated or "
                "real\").", ""]
    changes = [r for r in timeline.rows if r["kind"] != "start"]
    if not changes:
        out += ["Nothing changed while the runs ran: no impairment change, netem setting, "
                "fault, silent station, note or stop was recorded.", ""]
        return out
    out.append(f"What changed while the runs ran ({len(changes)} event(s); at the step each "
               "took effect):")
    out.append("")
    listed = [[r["unit"], r["seed"], r["phase"], r["episode"], r["step"], r["source"], r["kind"],
               r["detail"]] for r in changes[:MAX_EVENTS_LISTED]]
    out += md_table(["unit", "seed", "phase", "episode", "step", "source", "kind", "detail"],
                    listed)
    if len(changes) > MAX_EVENTS_LISTED:
        out.append("")
        out.append(f"... {len(changes) - MAX_EVENTS_LISTED} more in timeline.csv.")
    out.append("")
    return out
