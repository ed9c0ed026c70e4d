#!/usr/bin/python3
"""Paired differences between two learners' units, seed by seed, on the same held-out scenarios,
from results folders' metrics.csv (several folders, comma-separated, for seeds run apart):

    paired.py [--metric average_reward] FOLDER[,FOLDER...]:METHOD:VARIANT FOLDER[,...]:METHOD:VARIANT

For each training seed both have, the mean over the shared evaluation scenarios of A - B; then
the mean over seeds ± the 95 % Student-t interval across seeds (the report's), and A / B with
the same interval of the per-seed ratios."""
import argparse
import csv
import statistics
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts"))
from report.stats import mean_ci  # noqa: E402


def load(spec, metric):
    folders, method, variant = spec.split(":")
    by_seed = defaultdict(dict)  # seed -> episode -> value
    for folder in folders.split(","):
        with open(Path(folder) / "metrics.csv", newline="") as f:
            for r in csv.DictReader(f):
                if (r["phase"] == "eval" and r["metric"] == metric and r["method"] == method
                        and r["variant"] == variant):
                    by_seed[int(r.get("seed") or 1)][int(r["episode"])] = float(r["value"])
    if not by_seed:
        sys.exit(f"paired.py: no evaluation rows of {method}/{variant} in {folders}")
    return by_seed


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--metric", default="average_reward")
    ap.add_argument("a")
    ap.add_argument("b")
    args = ap.parse_args()
    a, b = load(args.a, args.metric), load(args.b, args.metric)
    diffs, ratios = [], []
    for seed in sorted(set(a) & set(b)):
        shared = sorted(set(a[seed]) & set(b[seed]))
        ma = statistics.mean(a[seed][e] for e in shared)
        mb = statistics.mean(b[seed][e] for e in shared)
        diffs.append(ma - mb)
        ratios.append(ma / mb)
        print(f"seed {seed}: {ma:.3f} - {mb:.3f} = {ma - mb:+.3f} over {len(shared)} scenarios")
    n, d, hd = mean_ci(diffs)
    _, r, hr = mean_ci(ratios)
    print(f"A - B = {d:+.3f} ± {hd:.3f}, A / B = {r:.3f} ± {hr:.3f} ({n} seeds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
