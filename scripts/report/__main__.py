#!/usr/bin/python3
"""Figures and report.md from one experiment's results (docs/EXPERIMENTS.md, "Outputs").

usage: scripts/report RESULTS_DIR

Reads what `couav experiment` wrote into RESULTS_DIR (metrics.csv, training_curves.csv,
optional gaps.csv, plan.txt, config.yaml, versions.txt, format.txt, units.csv) and writes, atomically
(temporary file in the same folder, then os.replace):

  figures/convergence.png      reward vs training episode, CoUAV-Pro, SAC, MASAC, DQN, per scale
                               (with seeds: mean over seeds and the min-max band)
  figures/overall.png          the paper's six criteria, grouped bars with 95 % CIs
  figures/communication.png    duplicate visits, satellite messages, bytes, cost (when present)
  figures/link_tradeoff.png    performance vs link use: CoUAV-Pro per T0, MASAC, SAC (when present)
  figures/link_degradation.png CoUAV-Pro per link profile and loss rate (when present)
  report.md                    what was run, tables of mean +- 95 % CI, figures, claims

and prints the results table (report.summary: per method and scale the average reward,
collection and completion rates, duplicate visits and satellite messages, mean +- 95 %
interval) and the path of report.md to standard output.

Every statistic is over evaluation episodes (phase "eval") of the "default" variant unless
stated; the 95 % confidence interval of a mean is Student's t: mean +- t(0.975, n-1) s / sqrt(n)
with s the sample standard deviation (n - 1 in the denominator). With several training seeds
of a method (one unit per seed), n is the seeds and the values are the per-seed means over the
shared held-out scenarios; with one run, n is the scenarios (report.seeds). Such folders also
get paired differences between methods and the episode where each seed's curve flattens.

A missing or malformed input (bad header, wrong field count, non-numeric value, a last line
without its line break) is reported with file and line, and the bad rows or files are ignored.
Exit status: 0 on success, 1 if metrics.csv is missing or unusable (a report.md saying so is
still written) or format.txt names a results format newer than this report reads (nothing is
written), 2 on a usage error. Debian's python3 with matplotlib (Agg) and numpy only.
"""
import os
import sys
from collections import defaultdict

# Run as a directory (python3 scripts/report ...), sys.path[0] is this package's own folder:
# replace it by its parent so that the modules are imported as the package "report" (and none
# of them shadows another module by its bare name). Compiled modules would land in
# scripts/report/__pycache__ inside the source tree: don't write them.
_HERE = os.path.dirname(os.path.abspath(__file__))
if sys.path and os.path.abspath(sys.path[0] or os.curdir) == _HERE:
    del sys.path[0]
sys.path.insert(0, os.path.dirname(_HERE))
sys.dont_write_bytecode = True

from report.claim_context import Claims  # noqa: E402
from report.claims import build_claims  # noqa: E402
from report.data import Data  # noqa: E402
from report.figures import (figure_communication, figure_convergence,  # noqa: E402
                            figure_link_degradation, figure_link_tradeoff, figure_overall)
from report.inputs import RESULTS_FORMAT  # noqa: E402
from report.sections import write_failure_report, write_report  # noqa: E402
from report.stats import NOT_REPRODUCED, NOTRUN, PARTLY, REPRODUCED  # noqa: E402
from report.summary import results_summary  # noqa: E402


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        sys.stderr.write(__doc__)
        return 2
    folder = argv[1]
    if not os.path.isdir(folder):
        sys.stderr.write(f"report: {folder}: not a directory\n")
        return 2
    data = Data(folder)
    if data.format is None or data.format > RESULTS_FORMAT:
        said = "not a format line" if data.format is None else f"results format {data.format}"
        sys.stderr.write(f"report: {os.path.join(folder, 'format.txt')}: {said}; this report "
                         f"reads results format {RESULTS_FORMAT} and earlier (a newer couav "
                         "wrote the folder: report it with that version)\n")
        return 1
    for t in (data.metrics, data.curves_table, data.gaps, data.units, data.methods_table):
        for p in t.problems:
            sys.stderr.write(f"report: {p}\n")
    report_path = os.path.join(folder, "report.md")
    if data.metrics.status != "ok":
        why = "file not found" if data.metrics.status == "missing" else data.metrics.reason
        data.metrics.reason = why
        sys.stderr.write(f"report: metrics.csv unusable ({why}); report.md says so\n")
        write_failure_report(data, report_path)
        return 1
    ignored = ignored_inputs(data)
    figs = draw_figures(data, os.path.join(folder, "figures"))
    claims, notes = Claims(), []
    pair_tables, reasons = build_claims(data, claims, notes)
    if any(v in (PARTLY, NOT_REPRODUCED) for v, _, _ in claims.lines):
        reasons.add("any")
    write_report(data, figs, claims, pair_tables, reasons, notes, ignored, report_path)
    counts = defaultdict(int)
    for v, _, _ in claims.lines:
        counts[v] += 1
    print("\n".join(results_summary(data)) + "\n")
    print(f"report: wrote {report_path} and figures/ ("
          + ", ".join(f"{counts[k]} {k}" for k in (REPRODUCED, PARTLY, NOT_REPRODUCED, NOTRUN))
          + ")")
    return 0


def ignored_inputs(data):
    """What report.md lists as ignored: whole optional files, and counts of ignored rows."""
    ignored = []
    for t in (data.curves_table, data.gaps, data.units, data.methods_table):
        if t.status == "unusable":
            ignored.append(f"{t.name} (whole file: {t.reason})")  # details under Inputs
        elif t.status == "missing" and t.name != "gaps.csv":
            ignored.append(f"{t.name} (missing)")
        if t.status == "ok" and t.ignored_rows:
            ignored.append(f"{t.ignored_rows} row(s) of {t.name}")
    if data.metrics.ignored_rows:
        ignored.append(f"{data.metrics.ignored_rows} row(s) of metrics.csv")
    return ignored


def draw_figures(data, figdir):
    """Draws every figure into figdir; returns what the report needs to know about them."""
    os.makedirs(figdir, exist_ok=True)
    figs = {}
    figs["convergence_drawn"] = figure_convergence(data, os.path.join(figdir, "convergence.png"))
    figure_overall(data, os.path.join(figdir, "overall.png"))
    optional = {
        "communication": figure_communication,
        "link_tradeoff": figure_link_tradeoff,
        "link_degradation": figure_link_degradation,
    }
    for name, fn in optional.items():
        path = os.path.join(figdir, name + ".png")
        figs[name] = fn(data, path)
        if not figs[name] and os.path.exists(path):
            os.unlink(path)  # a stale figure of an earlier report would contradict this one
    return figs


if __name__ == "__main__":
    sys.exit(main(sys.argv))
