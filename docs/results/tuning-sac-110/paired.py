#!/usr/bin/python3
"""Paired differences of every variant against a reference variant, on the same evaluation
scenarios (episode numbers), from one or more results folders' metrics.csv:

    paired.py [--metric average_reward] [--reference default] RESULTS_DIR...

A variant's mean is over its evaluation episodes; its difference to the reference is the mean of
the per-scenario differences ± the 95 % Student-t interval over the scenarios (one training run
per variant: the interval says nothing of training seeds)."""
import argparse
import csv
import statistics
import sys
from collections import defaultdict
from pathlib import Path

# The report's own statistics (scripts/report/stats.py): the same t interval as its tables.
sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts"))
from report.stats import mean_ci  # noqa: E402

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--metric", default="average_reward")
    ap.add_argument("--reference", default="default")
    ap.add_argument("folders", nargs="+", type=Path)
    a = ap.parse_args()
    values = defaultdict(dict)  # (method, variant) -> episode -> value
    for folder in a.folders:
        with open(folder / "metrics.csv", newline="") as f:
            for r in csv.DictReader(f):
                if r["phase"] == "eval" and r["metric"] == a.metric:
                    values[(r["method"], r["variant"])][int(r["episode"])] = float(r["value"])
    print(f"| method | variant | {a.metric} | − {a.reference} (paired, 95 % over scenarios) | n |")
    print("|---|---|---:|---:|---:|")
    for (method, variant), by_episode in sorted(values.items()):
        ref = values.get((method, a.reference))
        mean = statistics.mean(by_episode.values())
        if ref is None or variant == a.reference:
            print(f"| {method} | {variant} | {mean:.3f} | | {len(by_episode)} |")
            continue
        n, diff, half = mean_ci([v - ref[e] for e, v in by_episode.items() if e in ref])
        print(f"| {method} | {variant} | {mean:.3f} | {diff:+.3f} ± {half:.3f} | {n} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
