#!/usr/bin/env bash
# Runs whichever compose tool works here: the `docker compose` plugin, else Debian's
# docker-compose v1 (1.29, which reads the same compose.yaml). Arguments go through unchanged:
#
#   deploy/compose.sh up -d && deploy/compose.sh run --rm runner
#
# Before a command that starts containers (up, run, create, start, restart), the stack's
# keystore ($COUAV_KEYSTORE, default ./keystore) is brought up to date: `couav security init`
# (the host's build/release/bin/couav, else `couav` on PATH, else the image's) makes it the
# first time, and later keeps every key and signs the permissions again, so that the grants of
# this couav reach an existing keystore. Each enclave is then given to the image's user 10001
# (its key stays 0600) so that the container it is mounted into can read it; the CA keys under
# private/ stay the host's alone (docs/SECURITY.md, "Keys on one host and on several").
# Docker 20.10 and compose 1.29 cannot mount a sub-folder of a volume, hence the host.
set -euo pipefail
cd "$(dirname "$0")/.."

keystore="${COUAV_KEYSTORE:-./keystore}"
image="${COUAV_IMAGE:-couav:latest}"

starts_containers() {
  local a
  for a in "$@"; do
    case "$a" in up|run|create|start|restart) return 0 ;; esac
  done
  return 1
}

# The keystore made, or brought up to date.
make_keystore() {
  local couav=""
  if [ -x build/release/bin/couav ]; then couav=build/release/bin/couav
  elif command -v couav >/dev/null 2>&1; then couav="$(command -v couav)"
  fi
  local made=""
  [ -d "${keystore}/enclaves" ] || made=1
  mkdir -p "$keystore"
  local abs
  abs="$(cd "$keystore" && pwd)"
  if [ -n "$couav" ]; then
    "$couav" security init "$abs" >/dev/null
  else
    docker run --rm --network none --user "$(id -u):$(id -g)" -v "${abs}:/keys" "$image" \
      security init /keys >/dev/null
  fi
  # The enclaves to the image's user; the CA keys stay the host's.
  if [ "$(id -u)" -eq 0 ]; then
    chown -R 10001:10001 "${abs}/enclaves"
  else
    docker run --rm --network none --user 0:0 -v "${abs}/enclaves:/enclaves" \
      --entrypoint chown "$image" -R 10001:10001 /enclaves
  fi
  chmod 0700 "${abs}/private"
  [ -z "$made" ] || echo "compose.sh: made the stack's keystore in ${keystore} (couav security init)" >&2
}

if starts_containers "$@"; then make_keystore; fi

if docker compose version >/dev/null 2>&1; then
  exec docker compose "$@"
elif command -v docker-compose >/dev/null 2>&1; then
  exec docker-compose "$@"
fi
echo "compose.sh: neither 'docker compose' nor 'docker-compose' is installed" \
     "(deploy/install-docker.sh installs docker-compose)" >&2
exit 1
