#!/usr/bin/env bash
# Runs one fuzz target for $COUAV_FUZZ_SECONDS seconds (default 15) from its committed seeds,
# keeping what it finds in a work folder of the build tree (never in the committed corpus). The
# random seed is fixed ($COUAV_FUZZ_SEED, default 1), so that CI explores the inputs a longer run
# by hand with the same seed has explored first; set another to look elsewhere.
# A crash, a leak, a sanitizer report or an input slower than 10 s fails the test; the input is
# left in the work folder as crash-* / leak-* / timeout-* (docs/CONTRIBUTING.md, "Fuzzing").
#
# usage: run_fuzzer.sh TARGET SEEDS_DIR WORK_DIR
set -euo pipefail
target="$1"
seeds="$2"
work="$3"
mkdir -p "${work}/corpus"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
# The sanitizer runs' leak suppressions (third-party frames only, each with its reason).
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(cd "$(dirname "$0")/.." && pwd)/tests/sanitizers/lsan.supp}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
exec "${target}" -max_total_time="${COUAV_FUZZ_SECONDS:-15}" -timeout=10 -rss_limit_mb=2048 \
  -seed="${COUAV_FUZZ_SEED:-1}" -print_final_stats=1 -artifact_prefix="${work}/" "${work}/corpus" "${seeds}"
