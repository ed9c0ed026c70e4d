"""The results table the report prints to standard output when it has written report.md: one
row per method and scale (default variants, evaluation episodes) with the five figures a reader
looks at first, each mean ± the 95 % interval that report.md's tables give it, and which
interval that is. A plain-text table for a terminal or a log file; report.md has the rest."""
from report.methods import name_of
from report.seeds import interval_label

SUMMARY_METRICS = [("average_reward", "average reward"), ("collection_rate", "collection"),
                   ("completion_rate", "completion"), ("duplicate_visits", "duplicates"),
                   ("satellite_messages", "satellite msgs")]


def summary_rows(data):
    """[[method, |Tk|, cell per SUMMARY_METRICS ..., interval]] of the evaluation episodes."""
    rows = []
    for scale in data.scales("eval"):
        for m in data.methods("eval"):
            cells = [data.cell(m, scale, metric) for metric, _ in SUMMARY_METRICS]
            if all(c in ("not run", "no data") for c in cells):
                continue
            s = data.summary(m, scale, "average_reward")
            rows.append([name_of(m), str(scale)] + cells + [interval_label(s)])
    return rows


def text_table(header, rows):
    """Columns padded to their widest cell; the first two left-aligned, numbers right."""
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]

    def line(r):
        return "  ".join(str(c).ljust(w) if i < 2 or i == len(r) - 1 else str(c).rjust(w)
                         for i, (c, w) in enumerate(zip(r, widths))).rstrip()
    return [line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows]


def results_summary(data):
    """The lines to print: a heading and the table, or one line saying there is nothing."""
    rows = summary_rows(data)
    if not rows:
        return ["results: no evaluation episodes in metrics.csv"]
    header = ["method", "|Tk|"] + [label for _, label in SUMMARY_METRICS] + ["95 % interval"]
    return (["results (evaluation episodes; per round, mean ± 95 % interval):"] +
            text_table(header, rows))
