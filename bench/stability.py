#!/usr/bin/python3
"""Runs each paired benchmark program several times back to back and shows how far each
reported ratio moves between runs: the check behind docs/PERFORMANCE.md's claim that the
ratios hold still (within 10 %: (max - min) / median of the runs' ratios).

usage: bench/stability.py [--build DIR] [--runs N] [--pairs N] [--only PROGRAM]
(--pairs: each program's own default unless given)
Exit status 1 when a ratio moved by more than 10 %. Run it on a quiet machine.
"""
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

PROGRAMS = ["world_bench", "planners_bench", "rl_bench"]
BOUND = 0.10


def one_run(binary, pairs):
    with tempfile.TemporaryDirectory(prefix="couav-stability-") as out:
        extra = ["--pairs", str(pairs)] if pairs else []
        run = subprocess.run([binary, *extra, "--json", f"{out}/r.json"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stdout + run.stderr)
            raise SystemExit(f"stability: {binary} exited {run.returncode}")
        with open(f"{out}/r.json", encoding="utf-8") as f:
            return json.load(f)


def pytorch_ratio(build, pairs):
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "rl_vs_pytorch.py")
    extra = ["--pairs", str(pairs)] if pairs else []
    run = subprocess.run(["/usr/bin/python3", script, os.path.join(build, "bench", "rl_bench"),
                          *extra], capture_output=True, text=True)
    m = re.search(r"median ratio ([0-9.]+)", run.stdout)
    if m is None:
        sys.stderr.write(run.stdout + run.stderr)
        raise SystemExit("stability: rl_vs_pytorch.py printed no ratio")
    return float(m.group(1))


def main():
    args = sys.argv[1:]
    build, runs, pairs, only = "build/release", 5, None, None
    while args:
        a = args.pop(0)
        if a == "--build":
            build = args.pop(0)
        elif a == "--runs":
            runs = int(args.pop(0))
        elif a == "--pairs":
            pairs = int(args.pop(0))
        elif a == "--only":
            only = args.pop(0)
        else:
            print(__doc__, file=sys.stderr)
            return 2
    table = {}  # (program, kernel) -> [ratio per run]
    for program in [p for p in PROGRAMS if only in (None, p)]:
        binary = os.path.join(build, "bench", program)
        for _ in range(runs):
            for kernel, r in one_run(binary, pairs).items():
                table.setdefault((program, kernel), []).append(r["ratio"])
    if only in (None, "rl_vs_pytorch"):
        table[("rl_vs_pytorch", "SacUpdate / PyTorch")] = [pytorch_ratio(build, pairs)
                                                          for _ in range(runs)]
    worst = 0.0
    print(f"| program | kernel | ratio, {runs} runs | median | (max - min) / median |")
    print("|---|---|---|---:|---:|")
    for (program, kernel), ratios in table.items():
        med = statistics.median(ratios)
        spread = (max(ratios) - min(ratios)) / med
        worst = max(worst, spread)
        print(f"| {program} | {kernel} | {', '.join(f'{r:.4g}' for r in ratios)} | {med:.4g} | "
              f"{100 * spread:.1f} % |")
    print(f"largest spread {100 * worst:.1f} % (bound {100 * BOUND:.0f} %): "
          + ("PASS" if worst <= BOUND else "FAIL"))
    return 0 if worst <= BOUND else 1


if __name__ == "__main__":
    sys.exit(main())
