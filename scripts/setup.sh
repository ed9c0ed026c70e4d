#!/usr/bin/env bash
# Installs every Debian package the project needs to build, test and run. Idempotent: when all
# are present it does nothing; otherwise it runs `apt-get update` once and installs the rest.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config clang-format clang-tidy
  # libraries
  libeigen3-dev libyaml-cpp-dev libcli11-dev
  # tests and benchmarks; the fuzz targets build with clang and libFuzzer (scripts/fuzz.sh)
  libgtest-dev libgmock-dev valgrind clang-14 libclang-rt-14-dev
  # learning agents: libtorch; it links the reference BLAS unless OpenBLAS is present, which
  # is ten times slower. python3-torch is the side-by-side benchmark reference.
  libtorch-dev libopenblas0-pthread python3-torch
  # exact MILP reference of the SMD-MTSP
  coinor-libcbc-dev
  # services: Fast DDS data plane, gRPC control plane, durable metrics store
  libfastrtps-dev fastddsgen fastdds-tools libgrpc++-dev protobuf-compiler-grpc
  libprotobuf-dev protobuf-compiler libsqlite3-dev
  # figures of the experiment reports; the Python client (clients/python)
  python3-matplotlib python3-grpcio python3-protobuf
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}" >&2
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
