#!/usr/bin/env python3
"""Paired differences of every variant against a reference variant, on the same evaluation
scenarios (episode numbers), from one or more results folders' metrics.csv:

    paired.py [--metric average_reward] [--reference default] RESULTS_DIR...

A variant's mean is over its evaluation episodes; its difference to the reference is the mean of
the per-scenario differences ± the 95 % Student-t interval over the scenarios (one training run
per variant: the interval says nothing of training seeds)."""
import argparse
import csv
import math
import statistics
import sys
from collections import defaultdict
from pathlib import Path

# Two-sided 95 % Student-t quantiles by degrees of freedom (then the normal's 1.96).
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 9: 2.262, 19: 2.093, 29: 2.045,
       49: 2.010, 99: 1.984}


def t95(df):
    best = min((k for k in T95 if k >= df), default=None)
    return T95[best] if best is not None else 1.96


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
        diffs = [v - ref[e] for e, v in by_episode.items() if e in ref]
        half = t95(len(diffs) - 1) * statistics.stdev(diffs) / math.sqrt(len(diffs))
        print(f"| {method} | {variant} | {mean:.3f} | {statistics.mean(diffs):+.3f} ± {half:.3f} |"
              f" {len(diffs)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
