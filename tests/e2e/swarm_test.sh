#!/usr/bin/env bash
# The stack on a single-node Docker swarm (ctest label e2e; docs/DEPLOYMENT.md, "On a swarm"):
# deploy/swarm.sh up (swarm init if this engine is in none), one experiment through compose's
# runner on the stack's overlay network, the collector holding every round once with no missed
# decision, the per-round metrics equal to the embedded run of the same seed, the hardening a
# running task keeps (`docker inspect`: what swarm mode drops is listed, not failed), the stack
# removed and the swarm left as it was found.
#
#   tests/e2e/swarm_test.sh [COUAV_BINARY]
#
# Environment: as tests/e2e/compose_test.sh's (COUAV_E2E_METHOD, _EPISODES, _SEED, _KEEP), and
# COUAV_E2E_SWARM_NODES=N (default 0): N simulated worker nodes (tests/e2e/swarm_nodes.sh;
# ctest e2e_swarm_nodes, label slow), the stations checked to run on more than one node. It
# needs an engine in no swarm (it makes one advertising on the nodes' network). With
# COUAV_E2E_SWARM_KILL=1 as well (by hand, with COUAV_E2E_EPISODES=8; it fails today: see
# docs/DEPLOYMENT.md, "Several nodes on one machine"): the worker node that
# runs a station is killed a few steps into the third episode (its container, as a host's power
# would fail); swarm places its tasks on the other nodes and the run completes with every round
# once. A station placed again starts without its checkpoint (that was on the lost node's
# volume): the rounds before the kill are the embedded run's, the later ones are a fresh
# station's, and the test says how many differ.
set -euo pipefail
# shellcheck source=SCRIPTDIR/stack.sh
source "$(dirname "$0")/stack.sh"
# shellcheck source=SCRIPTDIR/swarm_nodes.sh
source "$(dirname "$0")/swarm_nodes.sh"

swarm_before="$(docker info --format '{{.Swarm.LocalNodeState}}')"
worker_nodes="${COUAV_E2E_SWARM_NODES:-0}"
kill_node="${COUAV_E2E_SWARM_KILL:-}"
if [ -n "$kill_node" ] && [ "$worker_nodes" -lt 1 ]; then
  echo "e2e: COUAV_E2E_SWARM_KILL needs COUAV_E2E_SWARM_NODES of at least 1"; exit 2
fi
if [ "$worker_nodes" -gt 0 ] && [ "$swarm_before" = active ]; then
  echo "e2e: skipped: COUAV_E2E_SWARM_NODES needs an engine in no swarm (this one is in one)"
  exit 77
fi
export COUAV_STACK="${project}" COUAV_SWARM_NETWORK="${project}-net"
# Host-mode published ports: free ones (swarm has no "any port" for them).
read -r COUAV_FLEET_PORT COUAV_METRICS_GRPC_PORT COUAV_METRICS_HTTP_PORT < <(python3 -c '
import socket
s = [socket.socket() for _ in range(3)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
export COUAV_FLEET_PORT COUAV_METRICS_GRPC_PORT COUAV_METRICS_HTTP_PORT
export COUAV_RESULTS_DIR="${work}/results"

before_cleanup() {
  if [ "$1" -ne 0 ]; then
    echo "e2e: failed; the stack's tasks and logs:"
    docker stack ps "$COUAV_STACK" --no-trunc --format '{{.Name}} {{.CurrentState}} {{.Error}}'
    local s
    for s in "${services[@]}"; do
      timeout 30 docker service logs --tail 20 "${COUAV_STACK}_${s}" 2>&1 | tail -20
    done
    [ -n "${COUAV_E2E_KEEP:-}" ] && return 0
  fi
  # A runner still going (an early exit of the node-lost path): stopped, its project removed.
  if [ -n "${runner_pid:-}" ] && kill -0 "$runner_pid" 2>/dev/null; then
    kill "$runner_pid" 2>/dev/null
    $SUDO "${root}/deploy/compose.sh" -p "${COUAV_STACK}-runner" -f compose.yaml \
      -f deploy/compose.overlay.yaml down -v >/dev/null 2>&1
  fi
  $SUDO "${root}/deploy/swarm.sh" down --volumes >/dev/null 2>&1
  nodes_down
  if [ "$swarm_before" != active ] && [ "$(docker info --format '{{.Swarm.LocalNodeState}}')" = active ]; then
    docker swarm leave --force >/dev/null 2>&1
  fi
}

t=$(date +%s.%N)
"$binary" run --method "$method" --episodes "$episodes" --eval-episodes "$eval_episodes" \
  --seed "$seed" --config "$COUAV_CONFIG" --run-id "$run_id" --csv "${work}/embedded.csv" \
  --quiet >"${work}/embedded.log" 2>&1 || { cat "${work}/embedded.log"; exit 1; }
log "embedded run in $(elapsed "$t") s"

if [ "$worker_nodes" -gt 0 ]; then
  t=$(date +%s.%N)
  nodes_up "$worker_nodes"
  log "${worker_nodes} simulated worker nodes joined, the image loaded on each, in $(elapsed "$t") s"
fi

t=$(date +%s.%N)
$SUDO env COUAV_KEYSTORE="$COUAV_KEYSTORE" "${root}/deploy/swarm.sh" up
log "stack deployed on a $((worker_nodes + 1))-node swarm (${#services[@]} services healthy) in" \
  "$(elapsed "$t") s"
if [ "$worker_nodes" -gt 0 ]; then
  task_nodes >"${work}/placement"
  station_nodes="$(grep '^station_' "${work}/placement" | awk '{print $2}' | sort -u | wc -l)"
  if [ "$station_nodes" -lt 2 ]; then
    echo "e2e: FAIL: the stations are not spread over the nodes:"; cat "${work}/placement"; exit 1
  fi
  log "placement: $(paste -sd ',' "${work}/placement"): the stations on ${station_nodes} nodes"
fi

t=$(date +%s.%N)
$SUDO env COUAV_KEYSTORE="$COUAV_KEYSTORE" "${root}/deploy/swarm.sh" run >"${work}/runner.log" 2>&1 &
runner_pid=$!
if [ -n "$kill_node" ]; then
  # The node of a station on a worker, killed a few steps into the third episode.
  victim="$(grep '^station_' "${work}/placement" | grep -F -f <(printf ' %s\n' "${node_names[@]}") |
    awk 'NR == 1 {print $2}' || true)"
  [ -n "$victim" ] || { echo "e2e: FAIL: no station on a worker node"; exit 1; }
  killed_episode=""
  for _ in $(seq 1 1200); do
    st="$(ctl_tls --target "127.0.0.1:${COUAV_FLEET_PORT}" status 2>/dev/null || true)"
    ep="$(sed -n 's/^episode: //p' <<<"$st" | head -1)"
    step="$(sed -n 's/^step: //p' <<<"$st" | head -1)"
    if [ "${ep:-0}" -ge 2 ] 2>/dev/null && [ "${step:-0}" -ge 3 ] 2>/dev/null; then
      killed_episode="$ep"; break
    fi
    grep -q "RUN_STATE_DONE" <<<"$st" && break
    sleep 0.1
  done
  [ -n "$killed_episode" ] || { echo "e2e: FAIL: the run ended before the kill: $st"; exit 1; }
  docker kill "$victim" >/dev/null
  log "killed node ${victim} (it ran $(grep " ${victim}$" "${work}/placement" | awk '{print $1}' |
    paste -sd ',' -)) at training episode ${killed_episode}, step ${step}"
fi
wait "$runner_pid" || { cat "${work}/runner.log"; echo "e2e: FAIL: the runner failed"; exit 1; }
log "run ${run_id} through the swarm's runner in $(elapsed "$t") s"
if [ -n "$kill_node" ]; then
  task_nodes >"${work}/placement-after"
  log "placement after: $(paste -sd ',' "${work}/placement-after")"
fi
export_csv="${COUAV_RESULTS_DIR}/${run_id}.csv"
[ -f "$export_csv" ] || { cat "${work}/runner.log"; echo "e2e: FAIL: no export ${export_csv}"; exit 1; }

# Every round once (the runner waited for them; the export has one row per round and metric).
expected=$((episodes + eval_episodes))
rounds="$(tail -n +2 "$export_csv" | cut -d, -f5,6 | sort -u | wc -l)"
[ "$rounds" = "$expected" ] ||
  { echo "e2e: FAIL: the collector holds ${rounds} rounds, not ${expected}"; exit 1; }
missed="$(awk -F, '$7 == "missed_decisions" { n += $8 } END { print n + 0 }' "$export_csv")"
[ "$missed" = 0 ] || { echo "e2e: FAIL: ${missed} missed decisions"; exit 1; }
if [ -n "$kill_node" ]; then
  # Training rounds before the killed episode: the embedded run's; the rest counted.
  before() { awk -F, -v k="$killed_episode" '$6 == "train" && $5 < k' "$1" | cut -d, -f5-8 | sort; }
  if ! diff <(before "${work}/embedded.csv") <(before "$export_csv") >"${work}/diff"; then
    echo "e2e: FAIL: the rounds before the kill differ from the embedded run's:"
    head -40 "${work}/diff"; exit 1
  fi
  differ="$(diff <(values "${work}/embedded.csv") <(values "$export_csv") | grep -c '^>' || true)"
  log "the collector holds ${expected} rounds once each, no missed decision; the rounds before" \
    "episode ${killed_episode} are the embedded run's; ${differ} metric values after differ" \
    "(a station placed again starts fresh)"
elif ! diff <(values "${work}/embedded.csv") <(values "$export_csv") >"${work}/diff"; then
  echo "e2e: FAIL: the swarm's run differs from the embedded run with seed ${seed}:"
  head -40 "${work}/diff"; exit 1
else
  log "the collector holds ${expected} rounds, no missed decision, the embedded run's metrics"
fi
# Participants made anew because a peer left out of their initial peers stayed silent once its
# name resolved (ManagedNode's watchdog; docs/DEPLOYMENT.md, "Discovery by name").
# (`docker service logs` can hang: bounded.)
remade="$(for s in "${services[@]}"; do timeout 30 docker service logs "${COUAV_STACK}_${s}" 2>&1; done |
  grep -c "resolves now but has not announced itself" || true)"
log "participants made anew for a peer left out: ${remade}"

# The hardening of a running task (stack deploy keeps some of compose's options only).
: >"${work}/hardening"
for c in $(docker ps -q --filter "label=com.docker.stack.namespace=${COUAV_STACK}"); do
  hardening "$c" >>"${work}/hardening"
done
kept="$(grep -cvE "no no-new-privileges|NoNewPrivs not set|no pids limit" "${work}/hardening" || true)"
if [ "$kept" -ne 0 ]; then
  echo "e2e: FAIL: a task lacks hardening that swarm mode keeps:"; cat "${work}/hardening"; exit 1
fi
log "hardening of the tasks: non-root, CapDrop ALL, read-only root, memory limits; swarm mode" \
  "drops: $(sed 's/^[^:]*: //' "${work}/hardening" | sort -u | paste -sd ';' -)"
log "PASS"
