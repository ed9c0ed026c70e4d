#!/usr/bin/env bash
# Builds the fuzz targets (preset fuzz: clang with libFuzzer, ASan and UBSan, only the code
# they fuzz) and runs each for $COUAV_FUZZ_SECONDS seconds (default 15) under ctest label fuzz.
# With --write-seeds it first rewrites the generated seed files in fuzz/corpus/ (commit them).
# Extra arguments go to ctest (e.g. -R world_state).
#
# usage: scripts/fuzz.sh [--write-seeds] [ctest arguments]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
# The release tree first: the fuzz tree links its learner library (libs/rl/CMakeLists.txt).
"${root}/scripts/build.sh" release
"${root}/scripts/build.sh" fuzz
if [ "${1:-}" = "--write-seeds" ]; then
  shift
  "${root}/build/fuzz/fuzz/fuzz_write_seeds" "${root}/fuzz/corpus"
fi
cd "${root}"
ctest --preset fuzz -j "$(nproc)" "$@"
