#!/usr/bin/env bash
# What the end-to-end tests of the containers share (sourced by tests/e2e/compose_test.sh and
# tests/e2e/network_faults_test.sh): a Docker engine and a compose tool (deploy/install-docker.sh),
# the runtime image of the binary under test (deploy/build-image.sh), a compose project, DDS
# domain, keystore and host ports of the test's own, the cleanup that leaves nothing of the
# project behind (and removes the stacks of earlier runs killed before theirs), and helpers:
# log, elapsed, compose, ctl_tls, stack_up, reconfigure, values, hardening. A script that
# brings up more than compose's project defines before_cleanup, which cleanup runs first.
#
# The sourcing script sets nothing first; it may set COUAV_E2E_* (compose_test.sh's header) and
# gets: root, binary, ctl (couav and couavctl copied into work), work, project, run_id, method,
# episodes, eval_episodes, seed, services, SUDO. Exit 77 (ctest: skipped) when Docker cannot be
# had: not root, no sudo and no docker access.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source_binary="$(readlink -f "${1:-${root}/build/release/bin/couav}")"
cd "$root"

method="${COUAV_E2E_METHOD:-masac}"
episodes="${COUAV_E2E_EPISODES:-2}"
eval_episodes="${COUAV_E2E_EVAL_EPISODES:-1}"
seed="${COUAV_E2E_SEED:-7}"
project="couav-e2e-$$-$(date +%s)"
run_id="e2e-${method}-${seed}"
work="$(mktemp -d /tmp/couav-e2e.XXXXXX)"
# One copy of the binaries for the image, the embedded run and the client calls (couavctl:
# the client without libtorch, built beside couav).
binary="${work}/couav"
ctl="${work}/couavctl"
cp "$source_binary" "$binary"
cp "$(dirname "$source_binary")/couavctl" "$ctl"
t0=$(date +%s.%N)
elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}'; }
log() { echo "e2e [$(elapsed "$t0") s] $*"; }

# --- a Docker engine ------------------------------------------------------------------------
if [ "$(id -u)" -ne 0 ] && ! sudo -n true 2>/dev/null && ! docker info >/dev/null 2>&1; then
  echo "e2e: skipped: needs root (or sudo, or access to a Docker engine) to install and run Docker"
  exit 77
fi
SUDO=""
if [ "$(id -u)" -ne 0 ] && ! docker info >/dev/null 2>&1; then SUDO="sudo"; fi
t=$(date +%s.%N)
"${root}/deploy/install-docker.sh"
log "docker engine ready in $(elapsed "$t") s"
docker() { if [ -n "$SUDO" ]; then sudo "$(command -v docker)" "$@"; else command docker "$@"; fi; }
compose() { $SUDO "${root}/deploy/compose.sh" -p "$project" "$@"; }

# --- the image ------------------------------------------------------------------------------
t=$(date +%s.%N)
$SUDO env COUAV_BINARY="$binary" "${root}/deploy/build-image.sh" "${COUAV_IMAGE:-couav:latest}"
log "image ready in $(elapsed "$t") s"

# --- the stack: its own project, DDS domain and host ports ------------------------------------
export COMPOSE_PROFILES=distributed
export COUAV_IMAGE="${COUAV_IMAGE:-couav:latest}"
export COUAV_METHOD="$method" COUAV_EPISODES="$episodes" COUAV_EVAL_EPISODES="$eval_episodes"
export COUAV_SEED="$seed" COUAV_RUN_ID="$run_id"
# shellcheck source=SCRIPTDIR/../../deploy/dds-domain.sh
source "${root}/deploy/dds-domain.sh"
reserve_dds_domain
export COUAV_DDS_PROFILE=couav_participant_udp
export COUAV_CONFIG="${root}/config/default.yaml"
export COUAV_PUBLISH=127.0.0.1 COUAV_FLEET_PORT="" COUAV_METRICS_GRPC_PORT="" COUAV_METRICS_HTTP_PORT=""
# A keystore of this run's own, made by deploy/compose.sh at the first `up`; the host's client
# calls below use its ctl identity.
export COUAV_KEYSTORE="${work}/keystore"
ctl_tls() { "$ctl" --tls "$COUAV_KEYSTORE" "$@"; }

# shellcheck disable=SC2086  # $left below: one id per word
cleanup() {
  local rc=$?
  set +e
  if declare -F before_cleanup >/dev/null; then before_cleanup "$rc"; fi
  if [ "$rc" -ne 0 ] && [ -n "${COUAV_E2E_KEEP:-}" ]; then
    echo "e2e: failed; the stack is left up: deploy/compose.sh -p ${project} ps"
    exit "$rc"
  fi
  if [ "$rc" -ne 0 ]; then
    echo "e2e: failed; the services' logs:"
    compose logs --no-color --tail 40 2>&1 | tail -200
  fi
  local s
  for s in "${services[@]}"; do  # delayers, partitions: whatever a test left on any service
    $SUDO "${root}/deploy/netem.sh" clear --project "$project" --service "$s" >/dev/null 2>&1
  done
  compose down -v --remove-orphans --timeout 20 >/dev/null 2>&1
  local left
  left="$(docker ps -aq --filter "label=com.docker.compose.project=${project}")"
  [ -n "$left" ] && docker rm -f $left >/dev/null
  left="$(docker network ls -q --filter "label=com.docker.compose.project=${project}")"
  [ -n "$left" ] && docker network rm $left >/dev/null
  left="$(docker volume ls -q --filter "label=com.docker.compose.project=${project}")"
  [ -n "$left" ] && docker volume rm $left >/dev/null
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 143' TERM INT HUP

# Stacks of earlier e2e runs that were killed before their cleanup (a ctest timeout): their
# project names hold the pid of a test that no longer runs.
for old in $(docker ps -a --format '{{.Label "com.docker.compose.project"}}' | grep '^couav-e2e-' | sort -u); do
  pid="$(cut -d- -f3 <<<"$old")"
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "e2e: removing the stack of an earlier run, ${old}"
    $SUDO "${root}/deploy/compose.sh" -p "$old" down -v --remove-orphans --timeout 5 >/dev/null 2>&1 || true
  fi
done

services=(fleet_sim satellite_link metrics_collector station_0 station_1 station_2 station_3)

# stack_up: the services up and healthy (at most 180 s), or the test fails.
stack_up() {
  local t healthy deadline states
  t=$(date +%s.%N)
  compose up -d "${services[@]}"
  # One `docker ps` per second (docker-compose v1 takes a second or more per call).
  healthy=0
  deadline=$(( $(date +%s) + 180 ))
  while [ "$(date +%s)" -lt "$deadline" ]; do
    states="$(docker ps -a --filter "label=com.docker.compose.project=${project}" \
              --format '{{.Label "com.docker.compose.service"}} {{.Status}}')"
    healthy=$(grep -c "(healthy)" <<<"$states" || true)
    [ "$healthy" -ge "${#services[@]}" ] && break
    if grep -q "Exited" <<<"$states"; then echo "e2e: a service exited:"; echo "$states"; exit 1; fi
    sleep 1
  done
  if [ "$healthy" -lt "${#services[@]}" ]; then
    echo "e2e: ${healthy} of ${#services[@]} services healthy after 180 s:"; echo "$states"; exit 1
  fi
  log "stack up (${#services[@]} services healthy) in $(elapsed "$t") s"
}

# hardening CONTAINER: prints what CONTAINER's `docker inspect` lacks of compose.yaml's
# hardening (nothing when it has all of it); for a running one also what its main process
# has: a non-root uid, no effective capability, NoNewPrivs.
hardening() {
  local c="$1" name user capdrop capadd secopt ro mem pids state
  IFS='|' read -r name user capdrop capadd secopt ro mem pids state < <(docker inspect -f \
    '{{.Name}}|{{.Config.User}}|{{json .HostConfig.CapDrop}}|{{json .HostConfig.CapAdd}}|{{json .HostConfig.SecurityOpt}}|{{.HostConfig.ReadonlyRootfs}}|{{.HostConfig.Memory}}|{{.HostConfig.PidsLimit}}|{{.State.Running}}' "$c")
  case "${user%%:*}" in ""|0|root) echo "${name#/}: runs as root (User '${user}')" ;; esac
  grep -qiE '"(cap_)?all"' <<<"$capdrop" ||
    echo "${name#/}: CapDrop ${capdrop}, not ALL"
  [ "$capadd" = null ] || [ "$capadd" = "[]" ] || echo "${name#/}: CapAdd ${capadd}"
  grep -qE '"no-new-privileges(:true|=true)?"' <<<"$secopt" ||
    echo "${name#/}: SecurityOpt ${secopt}, no no-new-privileges"
  [ "$ro" = true ] || echo "${name#/}: root filesystem not read-only"
  [[ "$mem" =~ ^[1-9][0-9]*$ ]] || echo "${name#/}: no memory limit (${mem})"
  [[ "$pids" =~ ^[1-9][0-9]*$ ]] || echo "${name#/}: no pids limit (${pids})"
  if [ "$state" = true ]; then
    local status
    status="$(docker exec "$c" cat /proc/1/status)"
    awk '$1 == "Uid:" && $2 == 0 {found=1} END {exit !found}' <<<"$status" &&
      echo "${name#/}: its process runs as uid 0"
    awk '$1 == "CapEff:" && $2 !~ /^0+$/ {found=1} END {exit !found}' <<<"$status" &&
      echo "${name#/}: its process has capabilities ($(grep CapEff <<<"$status"))"
    grep -qE '^NoNewPrivs:[[:space:]]*1' <<<"$status" || echo "${name#/}: NoNewPrivs not set"
  fi
  return 0
}

# The episode metrics of an export, comparable across runs: episode,phase,metric,value.
values() { tail -n +2 "$1" | cut -d, -f5-8 | sort; }

# reconfigure [--set K=V ...]: every service configured again with the seed (and the given
# keys), through its own identity inside its container: fresh agents, as checked starts need.
declare -A identity=([fleet_sim]=fleet_sim [satellite_link]=satellite_link
                     [metrics_collector]=metrics_collector [station_0]=station_agent_0
                     [station_1]=station_agent_1 [station_2]=station_agent_2
                     [station_3]=station_agent_3)
reconfigure() {
  local s
  for s in "${services[@]}"; do
    docker exec "$(compose ps -q "$s")" couav ctl --identity "${identity[$s]}" \
      --target 127.0.0.1:50051 configure --config /etc/couav/config.yaml \
      --set "seed=${seed}" "$@" >/dev/null ||
      { echo "e2e: FAIL: could not reconfigure ${s}"; exit 1; }
  done
}
