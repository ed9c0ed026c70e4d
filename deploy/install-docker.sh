#!/usr/bin/env bash
# Makes a Docker engine and a compose tool available on a Debian 12 machine (docs/DEPLOYMENT.md):
# installs docker.io, docker-compose and debootstrap with apt-get when they are missing, and
# starts dockerd by hand when no daemon answers (machines without systemd, like CI's VM).
# Idempotent: with a running engine and the packages present it only checks.
#
#   deploy/install-docker.sh          # then: deploy/compose.sh version
#
# Environment: COUAV_DOCKERD_LOG (default /var/log/couav-dockerd.log), the log of a dockerd this
# script starts; COUAV_DOCKER_WAIT_S (default 60), how long to wait for `docker info`.
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

packages=(docker.io docker-compose debootstrap debian-archive-keyring iproute2)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-docker: installing ${missing[*]}" >&2
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

wait_s="${COUAV_DOCKER_WAIT_S:-60}"
if ! $SUDO docker info >/dev/null 2>&1; then
  # With systemd the package's postinst has started it; try that first, then by hand.
  if [ -d /run/systemd/system ] && command -v systemctl >/dev/null; then
    $SUDO systemctl start docker >/dev/null 2>&1 || true
  fi
fi
if ! $SUDO docker info >/dev/null 2>&1; then
  if ! pgrep -x dockerd >/dev/null; then
    log="${COUAV_DOCKERD_LOG:-/var/log/couav-dockerd.log}"
    echo "install-docker: starting dockerd (log ${log})" >&2
    # setsid + nohup: the daemon outlives this script and the test that called it. Without the
    # descriptors this script inherited: a lock held by a caller (flock on a build lock) must
    # not be held by dockerd forever.
    (
      for fd in /proc/self/fd/*; do
        fd="${fd##*/}"
        if [ "$fd" -gt 2 ] 2>/dev/null; then eval "exec ${fd}>&-" 2>/dev/null || true; fi
      done
      exec $SUDO setsid nohup dockerd >>"${log}" 2>&1 </dev/null
    ) &
  fi
  for _ in $(seq 1 "${wait_s}"); do
    if $SUDO docker info >/dev/null 2>&1; then break; fi
    sleep 1
  done
fi
if ! $SUDO docker info >/dev/null 2>&1; then
  echo "install-docker: the Docker daemon does not answer after ${wait_s} s" \
       "(see ${COUAV_DOCKERD_LOG:-/var/log/couav-dockerd.log})" >&2
  exit 1
fi

# Which compose works: the `docker compose` plugin, else Debian's docker-compose v1.
if $SUDO docker compose version >/dev/null 2>&1; then
  echo "install-docker: engine $($SUDO docker version -f '{{.Server.Version}}'), compose: docker compose ($($SUDO docker compose version --short 2>/dev/null))" >&2
elif command -v docker-compose >/dev/null && docker-compose version >/dev/null 2>&1; then
  echo "install-docker: engine $($SUDO docker version -f '{{.Server.Version}}'), compose: docker-compose $(docker-compose version --short)" >&2
else
  echo "install-docker: neither 'docker compose' nor 'docker-compose' works" >&2
  exit 1
fi
