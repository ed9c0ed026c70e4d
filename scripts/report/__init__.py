"""The experiment report of couav: figures and report.md from one results folder.

Run as `/usr/bin/python3 scripts/report RESULTS_DIR` (see __main__.py and docs/EXPERIMENTS.md).
Modules: methods (the method lists, criteria and labels), inputs (reading the files), data (the
folder in memory), stats (statistics, CIs, comparisons), seeds (training seeds: intervals across
seeds, paired differences, where curves flatten), output (formatting, atomic writes), figures,
claims (one function per claim), sections, seed_sections, beyond and reasons (report.md's
sections).
"""
