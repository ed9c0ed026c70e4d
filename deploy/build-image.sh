#!/usr/bin/env bash
# Builds the runtime image of deploy/Dockerfile from the binary built on this host (nothing is
# compiled in the image): makes the base image first when it is missing
# (deploy/make-base-image.sh), derives the runtime Debian packages from the binary (ldd +
# dpkg -S) and passes them when they differ from the Dockerfile's list.
#
#   scripts/build.sh release && deploy/build-image.sh [TAG]     # default $COUAV_IMAGE or couav:latest
#
# COUAV_BINARY=FILE takes another build of couav (default build/release/bin/couav), and
# COUAV_CTL_BINARY its couavctl (default: beside it). The build
# context is a staging directory with only the binaries, deploy/dds/profiles.xml and
# deploy/healthcheck.sh, laid out as in the source tree (`docker build -f deploy/Dockerfile .`
# at the top of the tree works too: .dockerignore keeps its context to the same files).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
tag="${1:-${COUAV_IMAGE:-couav:latest}}"
binary="${COUAV_BINARY:-build/release/bin/couav}"
# couavctl: the gRPC client without libtorch (0.1 s to start instead of 1.4 s), for the
# runner's calls; the one built beside the binary unless COUAV_CTL_BINARY says otherwise.
ctl_binary="${COUAV_CTL_BINARY:-$(dirname "$binary")/couavctl}"
for b in "$binary" "$ctl_binary"; do
  if [ ! -x "$b" ]; then
    echo "build-image: no ${b}; build it first: scripts/build.sh release" >&2
    exit 1
  fi
done

deploy/make-base-image.sh debian:bookworm-slim

# Packages that hold the binary's NEEDED libraries, plus OpenBLAS (libtorch's fast BLAS),
# iproute2 (tc netem) and fastdds-tools (the Discovery Server). The C and C++ runtimes are in
# the base image already.
derived=""
if command -v dpkg >/dev/null; then
  needed=$(objdump -p "$binary" 2>/dev/null | awk '/NEEDED/{print $2}' || true)
  if [ -z "$needed" ]; then needed=$(ldd "$binary" | awk '{print $1}'); fi
  resolved=$(ldd "$binary")
  paths=()
  for lib in $needed; do
    path=$(awk -v l="$lib" '$1 == l {print $3}' <<<"$resolved")
    [ -n "$path" ] && paths+=("$path" "$(readlink -f "$path")")
  done
  # One dpkg -S for all (0.3 s per call); with merged /usr one of the two spellings matches.
  mapfile -t pkgs < <(dpkg -S "${paths[@]}" 2>/dev/null | cut -d: -f1 | tr ',' '\n' |
                      sed 's/ //g' | grep -vxE 'libc6|libstdc\+\+6|libgcc-s1' | sort -u || true)
  derived=$(printf '%s\n' "${pkgs[@]}" libopenblas0-pthread iproute2 fastdds-tools | sort -u | tr '\n' ' ')
fi
default=$(sed -n '/^ARG COUAV_RUNTIME_PACKAGES=/,/"$/p' deploy/Dockerfile |
          sed -e 's/^ARG COUAV_RUNTIME_PACKAGES="//' -e 's/["\\]//g' | tr ' ' '\n' | sed '/^$/d' |
          sort -u | tr '\n' ' ')
args=()
if [ -n "$derived" ] && [ "$derived" != "$default" ]; then
  echo "build-image: warning: the binary needs '${derived}'," \
       "deploy/Dockerfile lists '${default}'; building with the former (update the Dockerfile)" >&2
  args+=(--build-arg "COUAV_RUNTIME_PACKAGES=${derived}")
fi

context="$(mktemp -d /tmp/couav-image.XXXXXX)"
trap 'rm -rf "$context"' EXIT
mkdir -p "$context/build/release/bin" "$context/deploy/dds"
cp "$binary" "$context/build/release/bin/couav"
cp "$ctl_binary" "$context/build/release/bin/couavctl"
cp deploy/Dockerfile "$context/deploy/Dockerfile"
cp deploy/dds/profiles.xml "$context/deploy/dds/profiles.xml"
cp deploy/healthcheck.sh "$context/deploy/healthcheck.sh"

previous="$(docker image inspect -f '{{.Id}}' "$tag" 2>/dev/null || true)"
start=$(date +%s.%N)
docker build -q -f "$context/deploy/Dockerfile" -t "$tag" "${args[@]}" "$context" >/dev/null
# The image this tag named before (another binary) is left without a name: remove it, not the
# layers it shares with the new one.
if [ -n "$previous" ] && [ "$previous" != "$(docker image inspect -f '{{.Id}}' "$tag")" ] &&
   [ "$(docker image inspect -f '{{len .RepoTags}}' "$previous" 2>/dev/null)" = 0 ]; then
  docker rmi "$previous" >/dev/null 2>&1 || true
fi
echo "build-image: ${tag} built in $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}') s" \
     "($(docker image inspect -f '{{.Size}}' "$tag" | awk '{printf "%.0f MB", $1/1e6}'))" >&2
