#!/usr/bin/env bash
# couav on a Docker swarm: deploy/stack.yaml deployed, an experiment run through it, removed
# (docs/DEPLOYMENT.md, "On a swarm").
#
#   deploy/swarm.sh up      swarm init on this engine if it is in none (--advertise-addr
#                           $COUAV_SWARM_ADVERTISE, default the address of the default route),
#                           the node label the stack places by (couav.results=true, and
#                           couav.zone, on this node when no node has it), the keystore made
#                           or updated (deploy/keystore.sh), `docker stack deploy`, and a wait
#                           until every service's task is running and healthy (180 s at most)
#   deploy/swarm.sh run     compose's runner (compose.yaml) on the stack's overlay network: one
#                           experiment through couavctl (COUAV_METHOD, COUAV_EPISODES,
#                           COUAV_EVAL_EPISODES, COUAV_SEED, COUAV_RUN_ID as for compose), its
#                           CSV export copied to $COUAV_RESULTS_DIR (default ./results) from the
#                           collector's task on this node
#   deploy/swarm.sh down    the stack removed with its secrets and configs, then its network;
#                           `--volumes` removes this node's results volume too
#   deploy/swarm.sh ps      the stack's tasks
#
# The image ($COUAV_IMAGE, default couav:latest) must be on every node (deploy/build-image.sh
# there, or docker save | docker load): no registry is used. Environment: as compose.yaml's,
# plus COUAV_STACK (the stack's name, default couav) and COUAV_SWARM_NETWORK (its attachable
# overlay network, default couav-swarm).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"

stack="${COUAV_STACK:-couav}"
export COUAV_SWARM_NETWORK="${COUAV_SWARM_NETWORK:-couav-swarm}"
keystore="${COUAV_KEYSTORE:-./keystore}"
# shellcheck disable=SC2034  # read by deploy/keystore.sh
image="${COUAV_IMAGE:-couav:latest}"
# shellcheck source=SCRIPTDIR/keystore.sh
source deploy/keystore.sh
# deploy/stack.yaml's services (the same list as tests/e2e/stack.sh's).
services=(fleet_sim satellite_link metrics_collector station_0 station_1 station_2 station_3)

say() { echo "swarm.sh: $*" >&2; }

swarm_state() { docker info --format '{{.Swarm.LocalNodeState}}'; }

ensure_swarm() {
  [ "$(swarm_state)" = active ] && return 0
  local address="${COUAV_SWARM_ADVERTISE:-}"
  if [ -z "$address" ]; then
    address="$(ip -4 route get 1.1.1.1 2>/dev/null | sed -n 's/.* src \([0-9.]*\).*/\1/p')"
  fi
  docker swarm init --advertise-addr "${address:-127.0.0.1}" >/dev/null
  say "this engine is now a swarm manager (docker swarm init, ${address:-127.0.0.1})"
}

# couav.results=true and couav.zone=<hostname> on this node when no node carries them.
ensure_labels() {
  local node has=""
  for node in $(docker node ls -q); do
    if [ "$(docker node inspect "$node" --format '{{index .Spec.Labels "couav.results"}}')" = true ]; then
      has=1
    fi
  done
  if [ -z "$has" ]; then
    docker node update --label-add couav.results=true --label-add "couav.zone=$(hostname)" \
      "$(docker info --format '{{.Swarm.NodeID}}')" >/dev/null
    say "labelled this node couav.results=true (the collector and fleet_sim run here)"
  fi
}

# The stack's services with their replicas, on every node: "name running/desired" lines. A
# task with a healthcheck counts as running only once it is healthy.
task_states() {
  docker service ls --filter "label=com.docker.stack.namespace=${stack}" \
    --format '{{.Name}} {{.Replicas}}'
}

wait_healthy() {
  local deadline healthy states
  deadline=$(( $(date +%s) + ${COUAV_SWARM_UP_TIMEOUT_S:-180} ))
  while [ "$(date +%s)" -lt "$deadline" ]; do
    states="$(task_states)"
    healthy=$(grep -c " 1/1$" <<<"$states" || true)
    [ "$healthy" -ge "${#services[@]}" ] && return 0
    sleep 1
  done
  say "${healthy} of ${#services[@]} services healthy after ${COUAV_SWARM_UP_TIMEOUT_S:-180} s:"
  echo "$states" >&2
  docker stack ps "$stack" --no-trunc --format '{{.Name}} {{.CurrentState}} {{.Error}}' >&2
  return 1
}

up() {
  ensure_swarm
  ensure_labels
  make_keystore
  COUAV_KEYSTORE="$(cd "$keystore" && pwd)" \
    COUAV_CONFIG="$(readlink -f "${COUAV_CONFIG:-config/default.yaml}")" \
    COUAV_PROFILES="$(readlink -f "${COUAV_PROFILES:-deploy/dds/profiles.xml}")" \
    docker stack deploy --resolve-image never -c deploy/stack.yaml "$stack" >/dev/null
  wait_healthy
  say "stack ${stack} up: ${#services[@]} services healthy"
}

collector_container() {
  docker ps -q --filter "label=com.docker.stack.namespace=${stack}" \
    --filter "label=com.docker.swarm.service.name=${stack}_metrics_collector" | head -1
}

run() {
  local project="${stack}-runner"
  COUAV_OVERLAY_NETWORK="$COUAV_SWARM_NETWORK" "${root}/deploy/compose.sh" -p "$project" \
    -f compose.yaml -f deploy/compose.overlay.yaml run --rm --no-deps runner
  "${root}/deploy/compose.sh" -p "$project" -f compose.yaml -f deploy/compose.overlay.yaml \
    down -v >/dev/null 2>&1 || true
  local run_id="${COUAV_RUN_ID:-${COUAV_METHOD:-couav-pro}-${COUAV_SEED:-1}}"
  local out="${COUAV_RESULTS_DIR:-./results}"
  local collector
  collector="$(collector_container)"
  if [ -z "$collector" ]; then
    say "the collector's task is not on this node: its export is on that node's results volume"
    return 0
  fi
  mkdir -p "$out"
  docker cp "${collector}:/var/lib/couav/${run_id}.csv" "${out}/${run_id}.csv"
  say "exported ${out}/${run_id}.csv"
}

down() {
  docker stack rm "$stack" >/dev/null 2>&1 || true
  # The network goes once the tasks are gone; a volume only once no container holds it.
  local _
  for _ in $(seq 1 60); do
    [ -z "$(docker ps -aq --filter "label=com.docker.stack.namespace=${stack}")" ] &&
      ! docker network inspect "$COUAV_SWARM_NETWORK" >/dev/null 2>&1 && break
    sleep 1
  done
  if [ "${1:-}" = --volumes ]; then
    docker volume rm "${stack}_results" >/dev/null 2>&1 || true
  fi
  say "stack ${stack} removed"
}

case "${1:-}" in
  up) up ;;
  run) run ;;
  down) shift; down "$@" ;;
  ps) docker stack ps "$stack" ;;
  *) echo "usage: deploy/swarm.sh up|run|down [--volumes]|ps" >&2; exit 2 ;;
esac
