#!/usr/bin/env bash
# The static checks of CI: every C++ source formatted as .clang-format says
# (clang-format --dry-run -Werror), and clang-tidy with the committed .clang-tidy (its findings
# are errors; among its checks readability-function-size: no function over 80 lines) on every
# .cpp of libs/ and services/ but the torch files (below). Needs the release build's
# compile_commands.json and generated headers: it builds them first when they are missing.
#
# usage: scripts/lint.sh [FILE.cpp ...]   (default: all of them)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "${root}"
if [ ! -f build/release/compile_commands.json ]; then scripts/build.sh release >&2; fi

mapfile -t sources < <(git ls-files '*.cpp' '*.hpp' '*.h')
clang-format --dry-run -Werror "${sources[@]}"
echo "lint: clang-format: ${#sources[@]} files formatted"

if [ $# -gt 0 ]; then
  files=("$@")
else
  # Not libs/rl/src, the only files that include torch: clang 14 cannot compile Debian's
  # libtorch 1.13 headers against GCC 12's libstdc++ (c10::IValue is incomplete where
  # std::vector needs it), so clang-tidy would report only those errors. g++ builds them with
  # every warning of couav::warnings.
  mapfile -t files < <(git ls-files 'libs/*.cpp' 'services/*.cpp' | grep -v '^libs/rl/src/')
fi
# One clang-tidy per file, two at a time; the output of a file with findings is printed whole.
printf '%s\n' "${files[@]}" |
  xargs -P "$(nproc)" -I{} sh -c 'out=$(clang-tidy -p build/release --quiet "$1" 2>&1) ||
      { printf "%s\n" "$out"; exit 1; }' sh {}
echo "lint: clang-tidy: ${#files[@]} files, no findings"
