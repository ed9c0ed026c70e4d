#!/usr/bin/env bash
# End-to-end test of the containers (ctest label e2e): gets a Docker engine and a compose tool
# (deploy/install-docker.sh: apt-get docker.io, docker-compose, debootstrap; dockerd started
# by hand when none answers), makes the base image when missing and builds the runtime image
# from the binary under test (deploy/build-image.sh), brings compose.yaml up under a project
# name of its own, runs a short experiment through the gRPC client (the `runner` service:
# couav ctl start / wait / count / export), checks the collector from the host through its
# published gRPC port (every episode sample once, no duplicates, /metrics served), checks that
# the same seed gives the same episode metrics as the embedded `couav run`, and brings the
# stack down, leaving no container, network or volume of the project behind. On the way it
# checks the containers' hardening (docs/SECURITY.md, "Containers"): `docker inspect` of every
# service container and of the runner shows a non-root user, CapDrop ALL and no CapAdd,
# no-new-privileges, a read-only root filesystem, a memory and a pids limit, and each running
# service's process has no effective capability; deploy/netem.sh still delays packets
# (its helper container holds NET_ADMIN, no service does). And its security (docs/SECURITY.md):
# every service runs with DDS Security as its own identity and mutual TLS; a container on the
# stack's network without the keystore can neither call a control API (plaintext, or with a
# certificate of another CA) nor join the DDS domain (a fleet_sim of its own never sees the
# stack's station agents). And that a service that dies is survived (docs/RELIABILITY.md):
# station_2's process killed mid-run, compose starts it again and the run ends with the
# embedded run's results.
#
#   tests/e2e/compose_test.sh [COUAV_BINARY]     (root, or sudo for apt-get and docker)
#
# Environment: COUAV_E2E_METHOD (masac), COUAV_E2E_EPISODES (2), COUAV_E2E_EVAL_EPISODES (1),
# COUAV_E2E_SEED (7), COUAV_E2E_KEEP=1 (leave the stack up on failure, to look at it).
# Exit 77 (ctest: skipped) when Docker cannot be had: not root, no sudo and no docker access.
set -euo pipefail
# shellcheck source=SCRIPTDIR/stack.sh
source "$(dirname "$0")/stack.sh"

# The embedded run with the same seed and configuration, for the comparison below.
t=$(date +%s.%N)
"$binary" run --method "$method" --episodes "$episodes" --eval-episodes "$eval_episodes" \
  --seed "$seed" --config "$COUAV_CONFIG" --run-id "$run_id" --csv "${work}/embedded.csv" \
  --quiet >"${work}/embedded.log" 2>&1 || { cat "${work}/embedded.log"; exit 1; }
# And a longer one for the killed station below (long enough to kill a station in).
fault_episodes=8
"$binary" run --method "$method" --episodes "$fault_episodes" --eval-episodes "$eval_episodes" \
  --seed "$seed" --config "$COUAV_CONFIG" --run-id "${run_id}-fault" \
  --csv "${work}/embedded-fault.csv" --quiet >"${work}/embedded.log" 2>&1 ||
  { cat "${work}/embedded.log"; exit 1; }
log "embedded runs in $(elapsed "$t") s"

stack_up

# --- the containers' hardening (stack.sh's hardening) ------------------------------------------
t=$(date +%s.%N)
checked=0
: >"${work}/hardening"
for c in $(docker ps -q --filter "label=com.docker.compose.project=${project}"); do
  hardening "$c" >>"${work}/hardening"
  checked=$((checked + 1))
done
if [ -s "${work}/hardening" ] || [ "$checked" -lt "${#services[@]}" ]; then
  echo "e2e: FAIL: the containers are not hardened as compose.yaml should make them" \
       "(${checked} checked):"
  cat "${work}/hardening"
  exit 1
fi
log "hardening: ${checked} service containers non-root, CapDrop ALL, no CapAdd," \
    "no-new-privileges, read-only root, memory and pids limits ($(elapsed "$t") s)"

# --- the stack's security -----------------------------------------------------------------------
t=$(date +%s.%N)
for s in "${services[@]}"; do
  who="$s"
  case "$s" in station_*) who="station_agent_${s#station_}" ;; esac
  compose logs --no-color "$s" 2>&1 | grep -q "(mutual TLS), DDS domain [0-9]* with DDS Security as ${who}" ||
    { echo "e2e: FAIL: ${s} does not say it runs with mutual TLS and DDS Security as ${who}:"
      compose logs --no-color --tail 20 "$s"; exit 1; }
done
# A container on the stack's network, from the same image, without the keystore.
network="$(docker inspect -f '{{range $k, $v := .NetworkSettings.Networks}}{{$k}}{{end}}'            "$(compose ps -q fleet_sim)")"
outsider() {
  docker run --rm --network "$network" --user 10001:10001 --read-only --tmpfs /tmp     -e COUAV_DDS_DOMAIN -e COUAV_DDS_PROFILE=couav_participant_udp --entrypoint /bin/sh "$COUAV_IMAGE" -c "$1"
}
refused="$(outsider '
  couavctl --target fleet_sim:50051 state 2>&1 && echo "PLAINTEXT ANSWERED"
  couav security init /tmp/other >/dev/null
  couavctl --target fleet_sim:50051 --tls /tmp/other state 2>&1 && echo "OTHER CA ANSWERED"
  couav fleet_sim --grpc 127.0.0.1:50051 --startup-timeout-ms 8000 >/tmp/fleet.log 2>&1 &
  couavctl --target 127.0.0.1:50051 health >/dev/null 2>&1
  couavctl --target 127.0.0.1:50051 start --method masac --episodes 0 --eval-episodes 1     --run-id outsider 2>&1 | tail -1
  true')"
echo "$refused"
if grep -qE "PLAINTEXT ANSWERED|OTHER CA ANSWERED" <<<"$refused"; then
  echo "e2e: FAIL: a container without the keystore called a control API"; exit 1
fi
# Its Start is refused: no station's announcement reaches it (DDS Security refuses it).
if ! grep -qE "checked start: (satellite_link|station_agent/[0-3]) has not announced itself" \
    <<<"$refused"; then
  echo "e2e: FAIL: a fleet_sim without the keystore's identity was not refused the stations"; exit 1
fi
log "security: every service with DDS Security and mutual TLS; a container without the keystore" \
    "refused by the control APIs (plaintext, another CA) and by the DDS domain ($(elapsed "$t") s)"

# Real packet delay with no capability in any service: deploy/netem.sh's helper container
# (NET_ADMIN, in satellite_link's network namespace) applies tc netem, or where the kernel has
# no sch_netem its NFQUEUE stand-in takes over after tc's "unknown qdisc" (which the kernel
# says only to a caller that has NET_ADMIN: without it, "Operation not permitted").
# The stand-in needs root on the host (nsenter): with only access to a Docker engine, skipped.
t=$(date +%s.%N)
if [ "$(id -u)" -ne 0 ] && [ -z "$SUDO" ]; then
  log "netem: not checked (not root, no sudo: deploy/netem.sh's NFQUEUE way needs root)"
else
  netem_out="$($SUDO "${root}/deploy/netem.sh" apply --project "$project" --delay 5ms 2>&1)" ||
    { echo "e2e: FAIL: deploy/netem.sh apply:"; echo "$netem_out"; exit 1; }
  echo "$netem_out"
  if grep -q "not permitted" <<<"$netem_out" ||
     ! grep -qE "tc netem delay 5ms|nfqueue delay 5ms" <<<"$netem_out"; then
    echo "e2e: FAIL: deploy/netem.sh did not delay satellite_link's packets through its helper"
    exit 1
  fi
  $SUDO "${root}/deploy/netem.sh" clear --project "$project"
  log "netem: applied through the helper and cleared in $(elapsed "$t") s"
fi

# The experiment, driven through the gRPC client in the one-shot runner (kept until its
# hardening is checked, then removed).
t=$(date +%s.%N)
compose run --name "${project}-runner" -T runner | tee "${work}/runner.log"
hardening "${project}-runner" >"${work}/hardening"
docker rm "${project}-runner" >/dev/null
if [ -s "${work}/hardening" ]; then
  echo "e2e: FAIL: the runner is not hardened:"; cat "${work}/hardening"; exit 1
fi
log "experiment through the runner in $(elapsed "$t") s (runner hardened as the services)"

# The collector, checked from the host through its published gRPC port.
metrics_target="$(compose port metrics_collector 50051)"
fleet_target="$(compose port fleet_sim 50051)"
count="$(ctl_tls --target "$metrics_target" count --run-id "$run_id")"
echo "$count"
samples="$(sed -n 's/^episode_samples: //p' <<<"$count")"
duplicates="$(sed -n 's/^duplicates: //p' <<<"$count")"
expected=$((episodes + eval_episodes))
if [ "${samples:-0}" != "$expected" ] || [ "${duplicates:-0}" != 0 ]; then
  echo "e2e: FAIL: the collector holds ${samples:-0} episode samples (expected ${expected})" \
       "and ${duplicates:-0} duplicates (expected 0)"
  exit 1
fi
status="$(ctl_tls --target "$fleet_target" status)"
grep -q "state: RUN_STATE_DONE" <<<"$status" || { echo "e2e: FAIL: run not done: $status"; exit 1; }
missed="$(sed -n 's/^missed_decisions: //p' <<<"$status")"
[ "${missed:-0}" = 0 ] || { echo "e2e: FAIL: ${missed} missed decisions"; exit 1; }
# Prometheus text on /metrics (published HTTP port).
http="$(compose port metrics_collector 9464)"
exec 3<>"/dev/tcp/${http%:*}/${http##*:}"
printf 'GET /metrics HTTP/1.0\r\nHost: %s\r\n\r\n' "$http" >&3
scrape="$(timeout 10 cat <&3 || true)"
exec 3<&-
grep -q "^couav_" <<<"$scrape" || { echo "e2e: FAIL: /metrics has no couav_ samples"; exit 1; }
log "collector: ${samples} episode samples, 0 duplicates, 0 missed decisions, /metrics $(grep -c '^couav_' <<<"$scrape") samples"

# Same seed, same results: the compose run's export against the embedded run's CSV.
collector="$(compose ps -q metrics_collector)"
docker cp "${collector}:/var/lib/couav/${run_id}.csv" "${work}/compose.csv"
if ! diff <(values "${work}/embedded.csv") <(values "${work}/compose.csv") >"${work}/diff"; then
  echo "e2e: FAIL: the compose run differs from the embedded run with seed ${seed}:"
  head -40 "${work}/diff"
  exit 1
fi
rows=$(values "${work}/compose.csv" | wc -l)
[ "$rows" -gt 0 ] || { echo "e2e: FAIL: empty export"; exit 1; }
log "same seed, same results: ${rows} episode metric values equal to the embedded run's"


# Faults survived (docs/RELIABILITY.md): a run of $fault_episodes training episodes from fresh
# agents, station_2's process killed with SIGKILL from the host (as the kernel's OOM killer
# would) once the run is in its third episode. Compose starts it again (restart: unless-stopped), it takes its run up from
# its checkpoint on the results volume, fleet_sim plays the episode again, and the run ends
# with the embedded run's results and the fault in its timeline.
if [ "$(id -u)" -ne 0 ] && [ -z "$SUDO" ]; then
  log "a killed station: not checked (not root, no sudo: the kill is of a host pid)"
else
  t=$(date +%s.%N)
  reconfigure
  fault_id="${run_id}-fault"
  ctl_tls --target "$fleet_target" start --method "$method" --episodes "$fault_episodes" \
    --eval-episodes "$eval_episodes" --seed "$seed" --run-id "$fault_id" >/dev/null
  # The pid first (docker-compose takes a second to answer), then the kill at once once the run
  # is a few steps into its third episode: mid-episode, not at an episode's end, where a kill
  # between the station's checkpoint and its record leaves it an older record (its rounds then
  # differ by design: docs/RELIABILITY.md).
  victim="$(compose ps -q station_2)"
  victim_pid="$(docker inspect -f '{{.State.Pid}}' "$victim")"
  for _ in $(seq 1 600); do
    st="$(ctl_tls --target "$fleet_target" status)"
    ep="$(sed -n 's/^episode: //p' <<<"$st" | head -1)"
    step="$(sed -n 's/^step: //p' <<<"$st" | head -1)"
    [ "${ep:-0}" -ge 2 ] 2>/dev/null && [ "${step:-0}" -ge 3 ] 2>/dev/null && break
    grep -q "RUN_STATE_DONE" <<<"$st" && break
    sleep 0.05
  done
  grep -q "RUN_STATE_DONE" <<<"$st" && { echo "e2e: FAIL: the run ended before the kill"; exit 1; }
  $SUDO kill -9 "$victim_pid"
  fault_status="$(ctl_tls --target "$fleet_target" wait --quiet)"
  grep -q "state: RUN_STATE_DONE" <<<"$fault_status" ||
    { echo "e2e: FAIL: the run with a killed station is not done: $fault_status"; exit 1; }
  restarts="$(docker inspect -f '{{.RestartCount}}' "$victim")"
  [ "${restarts:-0}" -ge 1 ] || { echo "e2e: FAIL: compose did not start station_2 again"; exit 1; }
  for _ in $(seq 1 100); do
    n="$(ctl_tls --target "$metrics_target" count --run-id "$fault_id" | sed -n 's/^episode_samples: //p')"
    [ "${n:-0}" -ge $((fault_episodes + eval_episodes)) ] && break
    sleep 0.2
  done
  ctl_tls --target "$metrics_target" export "${fault_id}.csv" --run-id "$fault_id" >/dev/null
  docker cp "${collector}:/var/lib/couav/${fault_id}.csv" "${work}/fault.csv"
  if ! diff <(values "${work}/embedded-fault.csv") <(values "${work}/fault.csv") >"${work}/diff"; then
    echo "e2e: FAIL: the run with station_2 killed differs from the embedded run:"
    head -40 "${work}/diff"; echo "$fault_status"; exit 1
  fi
  ctl_tls --target "$metrics_target" timeline --run-id "$fault_id" | grep -q 'kind: "fault"' ||
    { echo "e2e: FAIL: no fault event in the timeline of ${fault_id}"; exit 1; }
  log "station_2 killed mid-run: started again by compose (${restarts} restart), the episode played again, results equal to the embedded run's, in $(elapsed "$t") s"
fi

# Live mode (docs/SERVICES.md): the same seed on a wall-clock step of 20 ms
# (world.wall_clock_speedup=500, every service reconfigured, as checked starts require) with
# 50 ms of real delay on station_2's packets (deploy/netem.sh, or its NFQUEUE stand-in): its
# answers come after their step, are missed and counted, and the run differs from the lockstep
# one above. The netem setting is in the run's timeline.
if [ "$(id -u)" -ne 0 ] && [ -z "$SUDO" ]; then
  log "live mode: not checked (not root, no sudo: deploy/netem.sh's NFQUEUE way needs root)"
else
  t=$(date +%s.%N)
  reconfigure --set world.wall_clock_speedup=500
  $SUDO "${root}/deploy/netem.sh" apply --project "$project" --service station_2 --delay 50ms \
    >"${work}/netem.live" 2>&1 || { echo "e2e: FAIL:"; cat "${work}/netem.live"; exit 1; }
  live_id="${run_id}-live"
  ctl_tls --target "$fleet_target" start --method "$method" --episodes "$episodes" \
    --eval-episodes "$eval_episodes" --seed "$seed" --run-id "$live_id" >/dev/null
  live_status="$(ctl_tls --target "$fleet_target" wait --quiet)"
  $SUDO "${root}/deploy/netem.sh" clear --project "$project" --service station_2 >/dev/null
  grep -q "state: RUN_STATE_DONE" <<<"$live_status" ||
    { echo "e2e: FAIL: live run not done: $live_status"; exit 1; }
  live_missed="$(sed -n 's/^missed_decisions: //p' <<<"$live_status")"
  for _ in $(seq 1 100); do
    n="$(ctl_tls --target "$metrics_target" count --run-id "$live_id" | sed -n 's/^episode_samples: //p')"
    [ "${n:-0}" -ge "$expected" ] && break
    sleep 0.2
  done
  ctl_tls --target "$metrics_target" export "${live_id}.csv" --run-id "$live_id" >/dev/null
  docker cp "${collector}:/var/lib/couav/${live_id}.csv" "${work}/live.csv"
  late="$(awk -F, '$7 == "late_decisions" { n += $8 } END { print n + 0 }' "${work}/live.csv")"
  timeline="$(ctl_tls --target "$metrics_target" timeline --run-id "$live_id")"
  if [ "${live_missed:-0}" = 0 ]; then
    echo "e2e: FAIL: live mode with 50 ms on station_2: no missed decision"; exit 1
  fi
  if diff -q <(values "${work}/compose.csv") <(values "${work}/live.csv") >/dev/null; then
    echo "e2e: FAIL: the live run with 50 ms on station_2 equals the lockstep run"; exit 1
  fi
  grep -q 'value: "wall"' <<<"$timeline" || { echo "e2e: FAIL: no clock: wall in"; echo "$timeline"; exit 1; }
  grep -q 'kind: "netem"' <<<"$timeline" || { echo "e2e: FAIL: no netem event in"; echo "$timeline"; exit 1; }
  log "live mode, 50 ms on station_2: ${live_missed} missed decisions (${late:-0} came late), results differ from lockstep, netem in the timeline, in $(elapsed "$t") s"
fi

# Down, and nothing of the project left behind.
t=$(date +%s.%N)
compose down -v --remove-orphans --timeout 20
left="$(docker ps -aq --filter "label=com.docker.compose.project=${project}")$(docker network ls -q --filter "label=com.docker.compose.project=${project}")$(docker volume ls -q --filter "label=com.docker.compose.project=${project}")"
[ -z "$left" ] || { echo "e2e: FAIL: left behind after down: ${left}"; exit 1; }
log "stack down in $(elapsed "$t") s; no container, network or volume left"
log "PASS"
