#!/usr/bin/python3
"""The benchmark regression gate: instruction counts of the benchmark kernels under callgrind,
against the committed baseline (bench/callgrind_baseline.json).

Each benchmark program (world_bench, planners_bench, rl_bench) runs its kernels with
`--callgrind` under `valgrind --tool=callgrind --collect-atstart=no`; the harness
(bench/support/pairs.hpp) switches collection on only inside each kernel's measured part and
dumps the count under the kernel's name. Instruction counts repeat exactly for the same binary,
inputs and environment, whatever else the machine is doing, so unlike a time a count that grew
is never noise.

Exit status 1 when a kernel's count per iteration grew past the tolerance, or a kernel has no
baseline; a count that fell past it is reported (lower the baseline in a commit that says why).
`--update` rewrites the baseline from this run instead: a deliberate change, committed on its
own with the reason in the commit message (docs/CONTRIBUTING.md).

usage: bench/callgrind_gate.py [--build DIR] [--baseline FILE] [--update] [--only PROGRAM]
                              [--pairs N]   (pairs of the reported time ratios; 0: none)
"""
import glob
import json
import os
import re
import subprocess
import sys
import tempfile
import time

PROGRAMS = ["world_bench", "planners_bench", "rl_bench"]
DEFAULT_TOLERANCE = 0.02  # 2 %: counts repeat exactly; this only absorbs library noise


def parse_dump(path):
    """(label, total instructions) of one callgrind dump, or None for a dump not from a kernel."""
    label, total = None, None
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("desc: Trigger: Client Request: "):
                label = line.split("Client Request: ", 1)[1].strip()
            elif line.startswith("totals:") or line.startswith("summary:"):
                total = int(line.split()[1])
    if label is None or total is None:
        return None
    return label, total


def uncountable_here(run):
    """Whether valgrind stopped at an instruction it cannot run in a library outside the project:
    on AMD hosts valgrind 3.19 does not know RDTSCP, which Highway (libhwy, which libtorch loads
    through OpenCV, FFmpeg and libjxl) runs in its load-time initialiser, so no program that links
    libtorch starts under valgrind there (seen on AMD EPYC, 2026-12-23). Such a program's kernels
    are reported as not counted on this machine; no count of our code is involved."""
    return run.returncode == -4 and "Unrecognised instruction" in run.stderr and "libhwy" in run.stderr


def count_program(binary):
    """{kernel: instructions per iteration} of one program, and the wall time it took."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    with tempfile.TemporaryDirectory(prefix="couav-callgrind-") as out:
        start = time.monotonic()
        run = subprocess.run(["valgrind", "--tool=callgrind", "--collect-atstart=no",
                              f"--callgrind-out-file={out}/cg.out", binary, "--callgrind"],
                             env=env, capture_output=True, text=True)
        elapsed = time.monotonic() - start
        if run.returncode != 0:
            if uncountable_here(run):
                return None, elapsed
            sys.stderr.write(run.stdout + run.stderr)
            raise SystemExit(f"callgrind_gate: {os.path.basename(binary)} exited {run.returncode}")
        counts = {}
        for path in glob.glob(f"{out}/cg.out*"):
            parsed = parse_dump(path)
            if parsed is None:
                continue
            label, total = parsed
            m = re.fullmatch(r"(.+) x(\d+)", label)
            if m is None:
                raise SystemExit(f"callgrind_gate: unexpected dump label {label!r} in {path}")
            counts[m.group(1)] = total // int(m.group(2))
        if not counts:
            raise SystemExit(f"callgrind_gate: no kernel counts from {binary}")
        return counts, elapsed


def time_ratios(binary, pairs):
    """{kernel: median per-pair time ratio to the reference kernel} (reported, never gated)."""
    with tempfile.TemporaryDirectory(prefix="couav-pairs-") as out:
        run = subprocess.run([binary, "--pairs", str(pairs), "--json", f"{out}/pairs.json"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stdout + run.stderr)
            raise SystemExit(f"callgrind_gate: {os.path.basename(binary)} exited {run.returncode}")
        with open(f"{out}/pairs.json", encoding="utf-8") as f:
            return {k: v["ratio"] for k, v in json.load(f).items()}


def compare(counts, baseline, tolerance, ratios=None):
    """Prints the table; returns the number of failures."""
    ratios = ratios or {}
    failures = 0
    print(f"{'kernel':<34} {'baseline':>14} {'now':>14} {'change':>8} {'time ratio':>10}  verdict")
    for name in sorted(counts):
        now = counts[name]
        base = baseline.get(name)
        ratio = f"{ratios[name]:10.4g}" if name in ratios else f"{'':>10}"
        if base is None:
            print(f"{name:<34} {'-':>14} {now:>14} {'':>8} {ratio}  FAIL: no baseline (run --update)")
            failures += 1
            continue
        change = now / base - 1.0
        if change > tolerance:
            verdict = f"FAIL: grew past {100 * tolerance:.0f} %"
            failures += 1
        elif change < -tolerance:
            verdict = "ok, fewer: lower the baseline (--update) in its own commit"
        else:
            verdict = "ok"
        print(f"{name:<34} {base:>14} {now:>14} {100 * change:>7.2f}% {ratio}  {verdict}")
    for name in sorted(set(baseline) - set(counts)):
        print(f"{name:<34} {baseline[name]:>14} {'-':>14} {'':>8}  (not run)")
    return failures


def main():
    args = sys.argv[1:]
    build, update, only, pairs = "build/release", False, None, 7
    baseline_path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "callgrind_baseline.json")
    while args:
        a = args.pop(0)
        if a == "--build":
            build = args.pop(0)
        elif a == "--baseline":
            baseline_path = args.pop(0)
        elif a == "--update":
            update = True
        elif a == "--only":
            only = args.pop(0)
        elif a == "--pairs":
            pairs = int(args.pop(0))
        else:
            print(__doc__, file=sys.stderr)
            return 2
    programs = [p for p in PROGRAMS if only in (None, p)]
    counts, ratios = {}, {}
    for program in programs:
        binary = os.path.join(build, "bench", program)
        c, elapsed = count_program(binary)
        if c is None:
            print(f"{program}: NOT COUNTED on this machine: valgrind cannot run libhwy's RDTSCP "
                  "(AMD host, valgrind 3.19); its kernels are listed as not run")
            continue
        print(f"{program}: {len(c)} kernels counted in {elapsed:.0f} s")
        counts.update(c)
        if pairs > 0 and not update:
            ratios.update(time_ratios(binary, pairs))
    stored = {"tolerance": DEFAULT_TOLERANCE, "counts": {}}
    if os.path.exists(baseline_path):
        with open(baseline_path, encoding="utf-8") as f:
            stored = json.load(f)
    if update:
        stored["counts"].update(counts)
        tmp = baseline_path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(stored, f, indent=2, sort_keys=True)
            f.write("\n")
        os.replace(tmp, baseline_path)
        print(f"baseline written: {baseline_path} ({len(counts)} kernels)")
        return 0
    failures = compare(counts, stored["counts"], stored.get("tolerance", DEFAULT_TOLERANCE), ratios)
    if pairs > 0:
        print(f"(time ratio: median of {pairs} pairs against the reference kernel, reported beside "
              "the count and never gated: docs/PERFORMANCE.md)")
    print("callgrind gate: " + ("PASS" if failures == 0 else f"FAIL ({failures})"))
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
