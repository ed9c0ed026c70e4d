#!/usr/bin/env bash
# Network faults between containers (ctest label slow: run by hand, docs/RELIABILITY.md,
# "Network faults"): the compose stack of tests/e2e/stack.sh, and three runs of the same seed
# against the embedded run's results.
#   1. 20 % loss and 100 ms delay on station_2's packets (deploy/netem.sh: tc netem, or its
#      NFQUEUE stand-in on kernels without sch_netem) under lockstep with the 30 s step
#      deadline: the run completes with no missed decision and the embedded run's results.
#   2. station_2 partitioned for 15 s mid-run (deploy/netem.sh partition: nothing in or out of
#      its interface; shorter than the 20 s DDS lease, so it is late, not lost), the same
#      deadline: the step waits it out; the same results.
#   3. The same partition with fleet_sim's step deadline at 3 s: the partitioned station's
#      decisions are missed and counted, the run completes, and once the cut heals the station
#      rejoins: the run's last episodes have no missed decision.
#   4. satellite_link, metrics_collector and fleet_sim in turn: a 15 s partition, then 20 % loss
#      and 100 ms delay, the 30 s deadline: no missed decision, the embedded run's results
#      (the fault matrix's partition and slow-link columns, docs/RELIABILITY.md).
# Each run's wall time is logged (the closing note of the fault-tolerance issue quotes them).
#
#   tests/e2e/network_faults_test.sh [COUAV_BINARY]     (root, or sudo: the faults need nsenter)
#
# Environment: COUAV_E2E_METHOD (masac), COUAV_E2E_EPISODES (here 6), COUAV_E2E_SEED (7),
# COUAV_E2E_KEEP=1. Exit 77 (skipped) without root or sudo.
set -euo pipefail
if [ "$(id -u)" -ne 0 ] && ! sudo -n true 2>/dev/null; then
  echo "e2e: skipped: the network faults need root or sudo (nsenter into a container)"
  exit 77
fi
export COUAV_E2E_EPISODES="${COUAV_E2E_EPISODES:-6}"
# shellcheck source=SCRIPTDIR/stack.sh
source "$(dirname "$0")/stack.sh"
# As root: the faults nsenter into the container (stack.sh's $SUDO is empty whenever docker
# answers without sudo).
netem_sudo=""
[ "$(id -u)" -ne 0 ] && netem_sudo="sudo"
# netem [--service S] ARGS...: deploy/netem.sh on S (default station_2).
netem() {
  local service=station_2
  if [ "$1" = --service ]; then service="$2"; shift 2; fi
  $netem_sudo "${root}/deploy/netem.sh" "$@" --project "$project" --service "$service"
}

t=$(date +%s.%N)
"$binary" run --method "$method" --episodes "$episodes" --eval-episodes "$eval_episodes" \
  --seed "$seed" --config "$COUAV_CONFIG" --run-id "$run_id" --csv "${work}/embedded.csv" \
  --quiet >"${work}/embedded.log" 2>&1 || { cat "${work}/embedded.log"; exit 1; }
log "embedded run in $(elapsed "$t") s"
stack_up
fleet_target="$(compose port fleet_sim 50051)"
metrics_target="$(compose port metrics_collector 50051)"
collector="$(compose ps -q metrics_collector)"
expected=$((episodes + eval_episodes))

# start ID: a run of the test's seed from freshly configured services.
start() {
  reconfigure
  ctl_tls --target "$fleet_target" start --method "$method" --episodes "$episodes" \
    --eval-episodes "$eval_episodes" --seed "$seed" --run-id "$1" >/dev/null
}
# wait_for_episode N: until the run is in its training episode N (fails if it ended first).
wait_for_episode() {
  local st
  for _ in $(seq 1 1200); do
    st="$(ctl_tls --target "$fleet_target" status)"
    [ "$(sed -n 's/^episode: //p' <<<"$st" | head -1)" -ge "$1" ] 2>/dev/null && return 0
    grep -q "RUN_STATE_DONE" <<<"$st" && { echo "e2e: FAIL: the run ended before episode $1"; exit 1; }
    sleep 0.1
  done
  echo "e2e: FAIL: the run did not reach episode $1"; exit 1
}
# finish ID: waits for the run, exports it to $work/ID.csv; prints the final status.
finish() {
  local status n
  status="$(ctl_tls --target "$fleet_target" wait --quiet)"
  grep -q "state: RUN_STATE_DONE" <<<"$status" ||
    { echo "e2e: FAIL: run $1 not done: $status" >&2; exit 1; }
  for _ in $(seq 1 100); do
    n="$(ctl_tls --target "$metrics_target" count --run-id "$1" | sed -n 's/^episode_samples: //p')"
    [ "${n:-0}" -ge "$expected" ] && break
    sleep 0.2
  done
  [ "${n:-0}" = "$expected" ] ||
    { echo "e2e: FAIL: run $1: the collector holds ${n:-0} episodes, not ${expected}" >&2; exit 1; }
  ctl_tls --target "$metrics_target" export "$1.csv" --run-id "$1" >/dev/null
  docker cp "${collector}:/var/lib/couav/$1.csv" "${work}/$1.csv"
  echo "$status"
}
# same_as_embedded ID: the run's episode metrics are the embedded run's.
same_as_embedded() {
  if ! diff <(values "${work}/embedded.csv") <(values "${work}/$1.csv") >"${work}/diff"; then
    echo "e2e: FAIL: run $1 differs from the embedded run with seed ${seed}:"
    head -40 "${work}/diff"; exit 1
  fi
}
missed_of() { local n; n="$(sed -n "s/^missed_decisions: //p" <<<"$1")"; echo "${n:-0}"; }  # 0 is not printed

# 1. Loss and delay on station_2, a deadline long enough.
t=$(date +%s.%N)
netem apply --delay 100ms --loss 20% | tail -1
start "${run_id}-lossy"
status="$(finish "${run_id}-lossy")"
netem clear >/dev/null
[ "$(missed_of "$status")" = 0 ] || { echo "e2e: FAIL: missed decisions with loss: $status"; exit 1; }
same_as_embedded "${run_id}-lossy"
log "20 % loss and 100 ms delay on station_2: no missed decision, the embedded run's results, in $(elapsed "$t") s"

# 2. A 15 s partition of station_2 mid-run, the step deadline (30 s) longer than it.
t=$(date +%s.%N)
start "${run_id}-cut"
wait_for_episode 1
netem partition --for 15s >"${work}/partition.log" 2>&1
status="$(finish "${run_id}-cut")"
[ "$(missed_of "$status")" = 0 ] || { echo "e2e: FAIL: missed decisions: $status"; exit 1; }
same_as_embedded "${run_id}-cut"
log "station_2 partitioned for 15 s, deadline 30 s: no missed decision, the embedded run's results, in $(elapsed "$t") s"

# 4. The other services, each partitioned for 15 s and then on a slow link (20 % loss, 100 ms),
# the 30 s deadline: fleet_sim and satellite_link are waited for at every step, the collector
# not at all (its samples arrive once the cut heals: RELIABLE, TRANSIENT_LOCAL). Every run
# completes with no missed decision and the embedded run's results.
for service in satellite_link metrics_collector fleet_sim; do
  t=$(date +%s.%N)
  start "${run_id}-cut-${service}"
  wait_for_episode 1
  netem --service "$service" partition --for 15s >"${work}/partition.log" 2>&1
  status="$(finish "${run_id}-cut-${service}")"
  [ "$(missed_of "$status")" = 0 ] || { echo "e2e: FAIL: missed decisions: $status"; exit 1; }
  same_as_embedded "${run_id}-cut-${service}"
  log "${service} partitioned for 15 s, deadline 30 s: no missed decision, the embedded run's results, in $(elapsed "$t") s"
  t=$(date +%s.%N)
  netem --service "$service" apply --delay 100ms --loss 20% | tail -1
  start "${run_id}-lossy-${service}"
  status="$(finish "${run_id}-lossy-${service}")"
  netem --service "$service" clear >/dev/null
  [ "$(missed_of "$status")" = 0 ] || { echo "e2e: FAIL: missed decisions with loss: $status"; exit 1; }
  same_as_embedded "${run_id}-lossy-${service}"
  log "20 % loss and 100 ms delay on ${service}: no missed decision, the embedded run's results, in $(elapsed "$t") s"
done

# 3. The same partition past a 3 s deadline (fleet_sim created again with it).
t=$(date +%s.%N)
export COUAV_STEP_DEADLINE_MS=3000
stack_up  # fleet_sim created again, the others as they are
fleet_target="$(compose port fleet_sim 50051)"
start "${run_id}-late"
wait_for_episode 1
netem partition --for 15s >"${work}/partition.log" 2>&1
status="$(finish "${run_id}-late")"
missed="$(missed_of "$status")"
[ "${missed:-0}" -gt 0 ] || { echo "e2e: FAIL: no missed decision past the deadline: $status"; exit 1; }
# The last training episode and the evaluation: after the cut healed, station_2 decides again.
tail_missed="$(awk -F, -v last=$((episodes - 1)) '$7 == "missed_decisions" &&
  (($6 == "train" && $5 == last) || $6 == "eval") { n += $8 } END { print n + 0 }' "${work}/${run_id}-late.csv")"
[ "$tail_missed" = 0 ] ||
  { echo "e2e: FAIL: ${tail_missed} missed decisions after the partition healed"; exit 1; }
ctl_tls --target "$metrics_target" timeline --run-id "${run_id}-late" | grep -q "partition healed" ||
  { echo "e2e: FAIL: the partition is not in the run's timeline"; exit 1; }
log "station_2 partitioned for 15 s, deadline 3 s: ${missed} missed decisions counted, none after it healed, in the timeline, in $(elapsed "$t") s"
log "PASS"
