#!/usr/bin/env bash
# Real latency injection between containers: delays, jitters and drops the packets a compose
# service's container sends on eth0, with `tc netem`. This is the second way beside the
# satellite link emulator (`couav ctl impair`): the emulator's latency is simulated time,
# deterministic and changes results; netem delays real packets, which under lockstep changes
# wall time, not results (docs/DEPLOYMENT.md, deploy/netem-experiment.sh).
#
#   deploy/netem.sh apply [--delay 50ms] [--jitter 10ms] [--loss 1%] [--service satellite_link]
#   deploy/netem.sh clear [--service S]         deploy/netem.sh show [--service S]
#   deploy/netem.sh partition [--service S] [--for 15s]    deploy/netem.sh heal [--service S]
#   options: --project NAME (default $COMPOSE_PROJECT_NAME, else the directory's name), --dev eth0
#
# No service holds NET_ADMIN (compose.yaml drops every capability): `tc` runs in a short-lived
# helper container of the target's own image that joins the target's network namespace
# (docker run --rm --network container:ID --cap-drop ALL --cap-add NET_ADMIN, read-only, as
# root with no-new-privileges) and exits; any service works with --service. Kernels without
# sch_netem (CONFIG_NET_SCH_NETEM unset: `tc` says "Specified qdisc kind is unknown"; CI's VM
# is one) get the same effect from an NFQUEUE rule in the container's network namespace and
# deploy/nfqueue_delay.py on the host holding each packet (needs root on the Docker host,
# nsenter, iptables and python3; no capability in any container). --method netem|nfqueue
# forces one. `partition` cuts the container off its network: iptables DROP rules for
# everything in and out of its interface, in its network namespace (root on the host and
# nsenter, as the NFQUEUE way; any kernel); with --for it heals after that long (or when the
# script is interrupted), else `heal` does; `clear` and `apply` heal it too. Its DDS peers
# see it silent, not gone, while the cut is shorter than the DDS lease (20 s):
# docs/RELIABILITY.md, "Network faults".
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"

action="${1:-}"
[ $# -gt 0 ] && shift
case "$action" in -h|--help) set -- --help ;; esac
service=satellite_link
project="${COMPOSE_PROJECT_NAME:-$(basename "$(dirname "$here")" | tr -cd 'a-z0-9_-')}"
dev=eth0
delay=50ms
jitter=0ms
loss=0%
method=auto
seed=1
hold=""
while [ $# -gt 0 ]; do
  case "$1" in
    --service) service="$2"; shift 2 ;;
    --project|-p) project="$2"; shift 2 ;;
    --dev) dev="$2"; shift 2 ;;
    --delay) delay="$2"; shift 2 ;;
    --jitter) jitter="$2"; shift 2 ;;
    --loss) loss="$2"; shift 2 ;;
    --method) method="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --for) hold="$2"; shift 2 ;;
    -h|--help) sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "netem.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done

containers=$(docker ps -q --filter "label=com.docker.compose.project=${project}" \
                          --filter "label=com.docker.compose.service=${service}")
if [ -z "$containers" ]; then
  echo "netem.sh: no running container of service '${service}' in project '${project}'" >&2
  exit 1
fi

ms() {  # 50ms | 0.05s | 50 -> milliseconds
  case "$1" in
    *ms) echo "${1%ms}" ;;
    *us) awk -v v="${1%us}" 'BEGIN{print v/1000}' ;;
    *s) awk -v v="${1%s}" 'BEGIN{print v*1000}' ;;
    *) echo "$1" ;;
  esac
}
probability() { awk -v v="${1%\%}" 'BEGIN{print v/100}'; }
state_file() { echo "/run/couav-netem-$1"; }

# tc ARGS... in the helper container: the target's image (the same iproute2), its network
# namespace, NET_ADMIN and nothing else, for the one call.
helper_tc() {
  local c="$1"
  shift
  docker run --rm --network "container:${c}" --user 0:0 --cap-drop ALL --cap-add NET_ADMIN \
    --security-opt no-new-privileges:true --read-only --memory 64m --memory-swap 64m \
    --pids-limit 16 --label couav.netem-helper=true --entrypoint tc \
    "$(docker inspect -f '{{.Image}}' "$c")" "$@"
}

apply_nfqueue() {
  local c="$1" pid queue
  pid=$(docker inspect -f '{{.State.Pid}}' "$c")
  queue=$(( 7 + $(printf '%d' "0x${c:0:4}") % 1000 ))
  nsenter -t "$pid" -n iptables -t mangle -A POSTROUTING -o "$dev" -j NFQUEUE \
    --queue-num "$queue" --queue-bypass
  # The delayer's socket lives in the container's network namespace; the process on the host.
  local args=(--queue "$queue" --delay-ms "$(ms "$delay")" --jitter-ms "$(ms "$jitter")"
              --loss "$(probability "$loss")" --seed "$seed")
  (  # without inherited descriptors (a caller's lock must not outlive it in the delayer)
    for fd in /proc/self/fd/*; do
      fd="${fd##*/}"
      if [ "$fd" -gt 2 ] 2>/dev/null; then eval "exec ${fd}>&-" 2>/dev/null || true; fi
    done
    exec nsenter -t "$pid" -n setsid python3 "$here/nfqueue_delay.py" "${args[@]}" \
      >>"$(state_file "$c").log" 2>&1 </dev/null
  ) &
  echo "$! $queue" >"$(state_file "$c")"
  sleep 0.3
  if ! kill -0 "$!" 2>/dev/null; then
    cat "$(state_file "$c").log" >&2
    clear_one "$c"
    return 1
  fi
  echo "netem.sh: ${service} (${c}): nfqueue delay ${delay} jitter ${jitter} loss ${loss} on ${dev} (no sch_netem in this kernel)"
}

# The partition's rules: both directions of the interface, in the container's namespace.
container_pid() { docker inspect -f '{{.State.Pid}}' "$1" 2>/dev/null || echo 0; }
partition_one() {
  local pid
  pid=$(container_pid "$1")
  nsenter -t "$pid" -n iptables -I INPUT -i "$dev" -j DROP
  nsenter -t "$pid" -n iptables -I OUTPUT -o "$dev" -j DROP
}
heal_one() {  # removes every copy of each rule (a partition applied twice)
  local pid
  pid=$(container_pid "$1")
  [ "$pid" != 0 ] || return 0  # not running: nothing to heal
  while nsenter -t "$pid" -n iptables -D INPUT -i "$dev" -j DROP 2>/dev/null; do :; done
  while nsenter -t "$pid" -n iptables -D OUTPUT -o "$dev" -j DROP 2>/dev/null; do :; done
}

clear_one() {
  local c="$1" pid queue
  heal_one "$c"
  # Reading the qdisc needs no capability (docker exec as the service's user); only a netem
  # qdisc this script set is removed, by the helper.
  if docker exec "$c" tc qdisc show dev "$dev" 2>/dev/null | grep -q netem; then
    helper_tc "$c" qdisc del dev "$dev" root >/dev/null 2>&1 || true
  fi
  if [ -f "$(state_file "$c")" ]; then
    read -r pid queue <"$(state_file "$c")"
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 1 50); do  # until it has written its counts and exited (or is a zombie)
      grep -qs '^State:[[:space:]]*[^Z]' "/proc/${pid}/status" || break
      sleep 0.1
    done
    local cpid
    cpid=$(docker inspect -f '{{.State.Pid}}' "$c" 2>/dev/null || echo 0)
    if [ "$cpid" != 0 ]; then
      nsenter -t "$cpid" -n iptables -t mangle -D POSTROUTING -o "$dev" -j NFQUEUE \
        --queue-num "$queue" --queue-bypass 2>/dev/null || true
    fi
    rm -f "$(state_file "$c")"
    tail -1 "$(state_file "$c").log" 2>/dev/null || true
    rm -f "$(state_file "$c").log"
  fi
}

for c in $containers; do
  case "$action" in
    apply)
      clear_one "$c" >/dev/null
      args=(delay "$delay")
      [ "$(ms "$jitter")" != 0 ] && args+=("$jitter")
      [ "$(probability "$loss")" != 0 ] && args+=(loss "$loss")
      if [ "$method" != nfqueue ] && err=$(helper_tc "$c" qdisc replace dev "$dev" root netem "${args[@]}" 2>&1); then
        echo "netem.sh: ${service} (${c}): tc netem ${args[*]} on ${dev}"
      elif [ "$method" = netem ]; then
        echo "netem.sh: tc netem failed in ${service}: ${err}" >&2
        exit 1
      else
        [ "$method" = auto ] && echo "netem.sh: tc netem failed (${err}); using nfqueue" >&2
        apply_nfqueue "$c"
      fi
      ;;
    clear) clear_one "$c"; echo "netem.sh: ${service} (${c}): cleared" ;;
    partition)
      heal_one "$c"
      partition_one "$c"
      echo "netem.sh: ${service} (${c}): partitioned (nothing in or out of ${dev})"
      ;;
    heal) heal_one "$c"; echo "netem.sh: ${service} (${c}): partition healed" ;;
    show)
      docker exec "$c" tc qdisc show dev "$dev"
      if nsenter -t "$(docker inspect -f '{{.State.Pid}}' "$c")" -n iptables -C OUTPUT -o "$dev" \
           -j DROP 2>/dev/null; then
        echo "partitioned"
      fi
      if [ -f "$(state_file "$c")" ]; then echo "nfqueue delayer: $(cat "$(state_file "$c")")"; fi
      ;;
    *) echo "netem.sh: give apply, clear, show, partition or heal (--help)" >&2; exit 2 ;;
  esac
done

# The change goes into the run's provenance (docs/SERVICES.md, "Provenance"): fleet_sim records
# it at the step its run has reached, or at step 0 of the next run. Best effort: a stack
# without a fleet_sim still gets its netem.
case "$action" in
  apply) what="${service}: delay ${delay} jitter ${jitter} loss ${loss} (${method})" ;;
  clear) what="${service}: cleared" ;;
  partition) what="${service}: partitioned${hold:+ for ${hold}}" ;;
  heal) what="${service}: partition healed" ;;
  *) what="" ;;
esac
fleet_container=$(docker ps -q --filter "label=com.docker.compose.project=${project}" \
                               --filter "label=com.docker.compose.service=fleet_sim" | head -1)
if [ -n "$what" ] && [ -n "$fleet_container" ]; then
  # As fleet_sim's own identity (its enclave is the one mounted there; a node lets itself in).
  if ! err=$(docker exec "$fleet_container" couav ctl --identity fleet_sim \
               --target 127.0.0.1:50051 event "$what" --kind netem --by deploy/netem.sh \
               2>&1 >/dev/null); then
    echo "netem.sh: not recorded in the run's timeline: ${err}" >&2
  fi
fi

# partition --for T: the cut held for T, then healed (and that recorded too); an interrupted
# wait heals as well.
if [ "$action" = partition ] && [ -n "$hold" ]; then
  trap 'for c in $containers; do heal_one "$c"; done; exit 130' INT TERM
  sleep "$(awk -v v="$(ms "$hold")" 'BEGIN{print v/1000}')" &
  wait $!  # a signal interrupts the wait (a foreground sleep would hold the trap back)
  exec "$0" heal --service "$service" --project "$project" --dev "$dev"
fi
