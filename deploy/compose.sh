#!/usr/bin/env bash
# Runs whichever compose tool works here: the `docker compose` plugin, else Debian's
# docker-compose v1 (1.29, which reads the same compose.yaml). Arguments go through unchanged:
#
#   deploy/compose.sh up -d && deploy/compose.sh run --rm runner
#
# Before a command that starts containers (up, run, create, start, restart), the stack's
# keystore ($COUAV_KEYSTORE, default ./keystore) is made or brought up to date
# (deploy/keystore.sh); each container mounts its own enclave from it. Docker 20.10 and
# compose 1.29 cannot mount a sub-folder of a volume, hence the host.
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

# shellcheck source=SCRIPTDIR/keystore.sh
source deploy/keystore.sh

if starts_containers "$@"; then make_keystore; fi

if docker compose version >/dev/null 2>&1; then
  exec docker compose "$@"
elif command -v docker-compose >/dev/null 2>&1; then
  exec docker-compose "$@"
fi
echo "compose.sh: neither 'docker compose' nor 'docker-compose' is installed" \
     "(deploy/install-docker.sh installs docker-compose)" >&2
exit 1
