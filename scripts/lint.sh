#!/usr/bin/env bash
# The static checks of CI: every C++ source formatted as .clang-format says
# (clang-format --dry-run -Werror), and clang-tidy with the committed .clang-tidy (its findings
# are errors; among its checks readability-function-size: no function over 80 lines) on every
# .cpp of libs/ and services/ (the torch files as C++17, one left out: below). Needs the
# release build's compile_commands.json and generated headers: it builds them first when they
# are missing.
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
  mapfile -t files < <(git ls-files 'libs/*.cpp' 'services/*.cpp')
fi
# The files that include libtorch: clang 14 cannot compile its 1.13 headers in C++20 mode
# against GCC 12's libstdc++ (std::vector's constexpr members need c10::IValue complete), so
# they are checked as C++17, which they are written in apart from agents.cpp. agents.cpp needs
# both (std::span and torch) and is left out; g++ builds it with every warning.
torch_cpp17=(libs/rl/src/adam.cpp libs/rl/src/losses.cpp libs/rl/src/networks.cpp
  libs/rl/src/tensor_archive.cpp)
left_out=(libs/rl/src/agents.cpp)
checks=()
for f in "${files[@]}"; do
  mode=""
  for t in "${torch_cpp17[@]}"; do [ "$f" = "$t" ] && mode="--extra-arg=-std=c++17"; done
  for t in "${left_out[@]}"; do [ "$f" = "$t" ] && mode="skip"; done
  [ "$mode" = skip ] || checks+=("$f${mode:+ $mode}")  # no trailing blank: xargs -L joins such a line with the next
done
# One clang-tidy per file, two at a time; the output of a file with findings is printed whole.
printf '%s\n' "${checks[@]}" |
  xargs -P "$(nproc)" -L1 sh -c 'out=$(clang-tidy -p build/release --quiet "$@" 2>&1) ||
      { printf "%s\n" "$out"; exit 1; }' sh
echo "lint: clang-tidy: ${#checks[@]} files, no findings (left out: ${left_out[*]})"
