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
# Environment: as tests/e2e/compose_test.sh's (COUAV_E2E_METHOD, _EPISODES, _SEED, _KEEP).
set -euo pipefail
# shellcheck source=SCRIPTDIR/stack.sh
source "$(dirname "$0")/stack.sh"

swarm_before="$(docker info --format '{{.Swarm.LocalNodeState}}')"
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
      docker service logs --tail 20 "${COUAV_STACK}_${s}" 2>&1 | tail -20
    done
    [ -n "${COUAV_E2E_KEEP:-}" ] && return 0
  fi
  $SUDO "${root}/deploy/swarm.sh" down --volumes >/dev/null 2>&1
  if [ "$swarm_before" != active ] && [ "$(docker info --format '{{.Swarm.LocalNodeState}}')" = active ]; then
    docker swarm leave --force >/dev/null 2>&1
  fi
}

t=$(date +%s.%N)
"$binary" run --method "$method" --episodes "$episodes" --eval-episodes "$eval_episodes" \
  --seed "$seed" --config "$COUAV_CONFIG" --run-id "$run_id" --csv "${work}/embedded.csv" \
  --quiet >"${work}/embedded.log" 2>&1 || { cat "${work}/embedded.log"; exit 1; }
log "embedded run in $(elapsed "$t") s"

t=$(date +%s.%N)
$SUDO env COUAV_KEYSTORE="$COUAV_KEYSTORE" "${root}/deploy/swarm.sh" up
log "stack deployed on a single-node swarm (${#services[@]} services healthy) in $(elapsed "$t") s"

t=$(date +%s.%N)
$SUDO env COUAV_KEYSTORE="$COUAV_KEYSTORE" "${root}/deploy/swarm.sh" run >"${work}/runner.log" 2>&1 ||
  { cat "${work}/runner.log"; echo "e2e: FAIL: the runner failed"; exit 1; }
log "run ${run_id} through the swarm's runner in $(elapsed "$t") s"
export_csv="${COUAV_RESULTS_DIR}/${run_id}.csv"
[ -f "$export_csv" ] || { cat "${work}/runner.log"; echo "e2e: FAIL: no export ${export_csv}"; exit 1; }

# Every round once (the runner waited for them; the export has one row per round and metric).
expected=$((episodes + eval_episodes))
rounds="$(tail -n +2 "$export_csv" | cut -d, -f5,6 | sort -u | wc -l)"
[ "$rounds" = "$expected" ] ||
  { echo "e2e: FAIL: the collector holds ${rounds} rounds, not ${expected}"; exit 1; }
missed="$(awk -F, '$7 == "missed_decisions" { n += $8 } END { print n + 0 }' "$export_csv")"
[ "$missed" = 0 ] || { echo "e2e: FAIL: ${missed} missed decisions"; exit 1; }
if ! diff <(values "${work}/embedded.csv") <(values "$export_csv") >"${work}/diff"; then
  echo "e2e: FAIL: the swarm's run differs from the embedded run with seed ${seed}:"
  head -40 "${work}/diff"; exit 1
fi
log "the collector holds ${expected} rounds, no missed decision, the embedded run's metrics"
# Participants made anew because a peer left out of their initial peers stayed silent once its
# name resolved (ManagedNode's watchdog; docs/DEPLOYMENT.md, "Discovery by name").
remade="$(for s in "${services[@]}"; do docker service logs "${COUAV_STACK}_${s}" 2>&1; done |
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
