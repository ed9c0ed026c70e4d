"""The results table the report prints to standard output when it has written report.md: one
row per method and scale (default variants, evaluation episodes) with the five figures a reader
looks at first, each mean ± the 95 % interval that report.md's tables give it, and which
interval that is. A plain-text table for a terminal or a log file; report.md has the rest."""
from report.methods import method_sort_key, name_of
from report.seeds import interval_label

SUMMARY_METRICS = [("average_reward", "average reward"), ("collection_rate", "collection"),
                   ("completion_rate", "completion"), ("duplicate_visits", "duplicates"),
                   ("satellite_messages", "satellite msgs")]


def summary_rows(data):
    """[[method, |Tk|, variant, cell per SUMMARY_METRICS ..., interval]] of the evaluation
    episodes: every method and variant, the default variant first."""
    rows = []
    for scale in data.scales("eval"):
        for m in sorted({m for (m, _, _) in data.groups("eval")}, key=method_sort_key):
            for v in data.variants(m, scale):
                cells = [data.cell(m, scale, metric, v) for metric, _ in SUMMARY_METRICS]
                if all(c in ("not run", "no data") for c in cells):
                    continue
                s = data.summary(m, scale, "average_reward", v)
                rows.append([name_of(m), str(scale), v] + cells + [interval_label(s)])
    return rows


def text_table(header, rows, text_columns):
    """Columns padded to their widest cell; the first `text_columns` and the last left-aligned,
    the numbers right-aligned."""
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]

    def line(r):
        return "  ".join(str(c).ljust(w) if i < text_columns or i == len(r) - 1 else str(c).rjust(w)
                         for i, (c, w) in enumerate(zip(r, widths))).rstrip()
    return [line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows]


def results_summary(data):
    """The lines to print: a heading and the table, or one line saying there is nothing."""
    rows = summary_rows(data)
    if not rows:
        return ["results: no evaluation episodes in metrics.csv"]
    header = ["method", "|Tk|", "variant"] + [label for _, label in SUMMARY_METRICS] + \
        ["95 % interval"]
    if all(r[2] == "default" for r in rows):  # no variants: no column for them
        header.pop(2)
        rows = [r[:2] + r[3:] for r in rows]
    text_columns = 3 if len(header) == len(SUMMARY_METRICS) + 4 else 2
    return (["results (evaluation episodes; per round, mean ± 95 % interval):"] +
            text_table(header, rows, text_columns))
