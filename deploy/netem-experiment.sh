#!/usr/bin/env bash
# The two ways of putting latency between the stations, side by side: the satellite link
# emulator (latency in simulated time) and real packet delay between containers (deploy/netem.sh:
# tc netem, or its NFQUEUE stand-in where the kernel has no sch_netem). One compose stack runs the
# same experiment (method, seed, configuration) under each condition, REPS times:
#
#   baseline         ideal link, no packet delay
#   emulator_geo     `couav ctl impair --profile geo` on satellite_link
#   emulator_30s     the emulator with 30 s latency on each hop (uplink and downlink)
#   netem_20ms       satellite_link's outgoing packets delayed 20 ms
#   netem_50ms_loss  delayed 50 ms +- 10 ms, 5 % of them dropped
# and the same latency both ways (docs/SERVICES.md, "Live mode"; a 10 s step in 20 ms):
#   emulator_25s_down  lockstep, the emulator's downlink 25 s late (2.5 steps)
#   live_baseline      live clock (world.wall_clock_speedup=500), ideal link, no packet delay
#   live_netem_50ms    live clock, satellite_link's packets 50 ms late (2.5 steps, for real)
# Live runs are not reproducible: compare live_netem_50ms with live_baseline, and
# emulator_25s_down with baseline.
#
# Before every run each service is reconfigured (`couav ctl configure`: fresh learners, the
# configured link), which equals a fresh stack: the baseline's repetitions must be identical.
# It prints the lockstep run's wall time (median and range over the repetitions), the
# emulator's statistics and whether the episode metrics equal the baseline's; docs/DEPLOYMENT.md
# shows a result.
#
#   deploy/netem-experiment.sh        (after deploy/install-docker.sh and deploy/build-image.sh)
#
# Environment: COUAV_METHOD (couav-pro: it uses the satellite link), COUAV_EPISODES (2),
# COUAV_EVAL_EPISODES (1), COUAV_SEED (3), REPS (3), COUAV_SET (configuration overrides of every
# service, default rl.warmup_transitions=32: with the default 500 the short run is all warm-up,
# random actions, and nothing the link delivers could change a decision), COUAV_IMAGE (couav:latest), NETEM_METHOD
# (auto|netem|nfqueue, see deploy/netem.sh), CONDITIONS (the names to run, default all).
# Needs root on the Docker host for the NFQUEUE way.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
couav_source="${COUAV:-${root}/build/release/bin/couav}"
method="${COUAV_METHOD:-couav-pro}"
episodes="${COUAV_EPISODES:-2}"
eval_episodes="${COUAV_EVAL_EPISODES:-1}"
seed="${COUAV_SEED:-3}"
reps="${REPS:-3}"
overrides=(--set "seed=${seed}")
for kv in ${COUAV_SET-rl.warmup_transitions=32}; do overrides+=(--set "$kv"); done
work="$(mktemp -d /tmp/couav-netem.XXXXXX)"
# A copy for the client calls: a rebuild of the tree during the experiment must not break it.
couav="${work}/couav"
cp "$couav_source" "$couav"
project="couav-netem-$$"
services=(fleet_sim satellite_link metrics_collector station_0 station_1 station_2 station_3)
# Every service, the collector too: a Start checks that all are configured alike.
reconfigured=(satellite_link metrics_collector station_0 station_1 station_2 station_3 fleet_sim)
declare -A identity=([fleet_sim]=fleet_sim [satellite_link]=satellite_link
                     [metrics_collector]=metrics_collector [station_0]=station_agent_0
                     [station_1]=station_agent_1 [station_2]=station_agent_2
                     [station_3]=station_agent_3)

export COMPOSE_PROFILES=distributed COUAV_IMAGE="${COUAV_IMAGE:-couav:latest}"
export COUAV_METHOD="$method" COUAV_SEED="$seed" COUAV_CONFIG="${root}/config/default.yaml"
export COUAV_DDS_PROFILE=couav_participant_udp
# shellcheck source=SCRIPTDIR/dds-domain.sh
source "${root}/deploy/dds-domain.sh"
reserve_dds_domain
export COUAV_PUBLISH=127.0.0.1 COUAV_FLEET_PORT="" COUAV_METRICS_GRPC_PORT="" COUAV_METRICS_HTTP_PORT=""
compose=(deploy/compose.sh -p "$project")

cleanup() {
  local rc=$?
  deploy/netem.sh clear --project "$project" >/dev/null 2>&1 || true
  "${compose[@]}" down -v --remove-orphans --timeout 10 >/dev/null 2>&1 || true
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 143' TERM INT HUP

"${compose[@]}" up -d "${services[@]}" >/dev/null 2>&1
deadline=$(( $(date +%s) + 180 ))
healthy=0
while [ "$healthy" -lt "${#services[@]}" ] && [ "$(date +%s)" -lt "$deadline" ]; do
  sleep 1
  healthy=$(docker ps --filter "label=com.docker.compose.project=${project}" \
            --format '{{.Status}}' | grep -c "(healthy)" || true)
done
[ "$healthy" -ge "${#services[@]}" ] || { echo "netem-experiment: the stack is not healthy" >&2; exit 1; }
declare -A container
for s in "${services[@]}"; do container[$s]="$("${compose[@]}" ps -q "$s")"; done
fleet="$("${compose[@]}" port fleet_sim 50051)"
metrics="$("${compose[@]}" port metrics_collector 50051)"
# In a service's container, as its own identity (the only enclave mounted there); from the host
# as ctl, with the stack's keystore.
inside() {
  local s="$1"; shift
  docker exec "${container[$s]}" couav ctl --identity "${identity[$s]}" --target 127.0.0.1:50051 "$@"
}
export COUAV_TLS_DIR="${COUAV_KEYSTORE:-${root}/keystore}"

# One run: reconfigure, impair, run, collect. Prints the wall time; leaves NAME.values.
run_once() {
  local name="$1" fields="$2" netem="$3" run_id="$4" speedup="${5:-0}"
  for s in "${reconfigured[@]}"; do
    inside "$s" configure --config /etc/couav/config.yaml "${overrides[@]}" \
      --set "world.wall_clock_speedup=${speedup}" >/dev/null
  done
  if [ -n "$fields" ]; then
    # shellcheck disable=SC2086
    inside satellite_link impair $fields >/dev/null
  fi
  if [ -n "$netem" ]; then
    # shellcheck disable=SC2086
    deploy/netem.sh apply --project "$project" --method "${NETEM_METHOD:-auto}" $netem \
      >"${work}/netem.apply" 2>&1
  fi
  "$couav" ctl --target "$fleet" start --method "$method" --episodes "$episodes" \
    --eval-episodes "$eval_episodes" --seed "$seed" --run-id "$run_id" >/dev/null
  local t
  t=$(date +%s.%N)
  "$couav" ctl --target "$fleet" wait --quiet >/dev/null
  awk -v a="$t" -v b="$(date +%s.%N)" 'BEGIN{printf "%.2f\n", b-a}'
  if [ -n "$netem" ]; then
    deploy/netem.sh clear --project "$project" >"${work}/netem.clear" 2>&1
  fi
  inside satellite_link link-stats >"${work}/link.stats"
  local expected=$((episodes + eval_episodes)) n=0
  for _ in $(seq 1 100); do
    n="$("$couav" ctl --target "$metrics" count --run-id "$run_id" | sed -n 's/^episode_samples: //p')"
    [ "${n:-0}" -ge "$expected" ] && break
    sleep 0.2
  done
  "$couav" ctl --target "$metrics" export "${run_id}.csv" --run-id "$run_id" >/dev/null
  docker cp "${container[metrics_collector]}:/var/lib/couav/${run_id}.csv" "${work}/${run_id}.csv"
  tail -n +2 "${work}/${run_id}.csv" | cut -d, -f5-8 | sort >"${work}/${run_id}.values"
}

# condition name, emulator impairments ("" = ideal), netem options ("" = none), live clock's
# speed-up (0 or none: lockstep)
condition() {
  local name="$1" fields="$2" netem="$3" speedup="${4:-0}" walls=() r same=""
  if [ -n "${CONDITIONS:-}" ] && ! grep -qw -- "$name" <<<"$CONDITIONS"; then return; fi
  for r in $(seq 1 "$reps"); do
    walls+=("$(run_once "$name" "$fields" "$netem" "${name}-${r}" "$speedup")")
    if [ "$r" -gt 1 ] && ! cmp -s "${work}/${name}-1.values" "${work}/${name}-${r}.values"; then
      same="repetitions DIFFER; "
    fi
  done
  local values="${work}/${name}-1.values" ref=baseline
  [[ "$name" == live_* ]] && ref=live_baseline  # live runs against the live clock's own
  if [ "$name" = "$ref" ]; then
    same+="(reference)"
  elif [ ! -f "${work}/${ref}-1.values" ]; then
    same+="(${ref} not run)"
  elif cmp -s "${work}/${ref}-1.values" "$values"; then
    same+="identical"
  else
    local changed
    changed="$(diff "${work}/${ref}-1.values" "$values" | sed -n 's/^> [^,]*,[^,]*,\([^,]*\),.*/\1/p' |
               sort -u | tr '\n' ' ' | sed 's/ $//' || true)"
    same+="differ: ${changed}"
  fi
  local steps median range how="-" lost messages
  steps="$(awk -F, '$3 == "steps" {s += $4} END {print s + 0}' "$values")"
  median="$(printf '%s\n' "${walls[@]}" | sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}')"
  range="$(printf '%s\n' "${walls[@]}" | sort -n | sed -n '1p;$p' | tr '\n' ' ' | awk '{printf "%s-%s", $1, $2}')"
  if [ -n "$netem" ]; then
    how="$(tail -1 "${work}/netem.apply" | sed -e 's/^netem.sh: [^:]*: //' -e 's/ on eth0.*//')"
    local held
    held="$(sed -n 's/^nfqueue_delay: \([0-9]* packets, [0-9]* dropped\).*/\1/p' "${work}/netem.clear")"
    [ -z "$held" ] || how+=" (last run: ${held})"
  fi
  lost="$(sed -n 's/^lost: //p' "${work}/link.stats" | head -1)"
  messages="$(sed -n 's/^messages: //p' "${work}/link.stats" | head -1)"
  local sums
  sums="$(awk -F, '$3 == "missed_decisions" {m += $4} $3 == "late_link_responses" {l += $4}
                  END {printf "%d / %d", m, l}' "$values")"
  printf '| %s | %s | %s | %s (%s) | %s ms | %s/%s | %s | %s | %s | %s |\n' "$name" "${fields:-ideal}" "$how" \
    "$median" "$range" "$(awk -v w="$median" -v s="$steps" 'BEGIN{printf "%.1f", 1000*w/s}')" \
    "${lost:-0}" "${messages:-0}" \
    "$(awk -F, '$2 == "eval" && $3 == "completion_rate" {printf "%.4f", $4}' "$values")" \
    "$(awk -F, '$2 == "eval" && $3 == "satellite_cost" {printf "%.4f", $4}' "$values")" "$sums" "$same"
}

echo "netem-experiment: ${method}, ${episodes} training + ${eval_episodes} evaluation episodes" \
     "($((episodes + eval_episodes)) rounds), seed ${seed}, ${overrides[*]}, ${reps} repetitions," \
     "image ${COUAV_IMAGE}"
echo
echo "| condition | emulator | real packets leaving satellite_link (eth0) | run wall time, s: median (range) | per lockstep step | emulator lost/messages (last run) | eval completion | eval satellite cost | missed decisions / late link answers (all rounds) | episode metrics vs baseline (live_*: vs live_baseline) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
condition baseline "" ""
condition emulator_geo "--profile geo" ""
condition emulator_30s "--field uplink_latency_s=30 --field downlink_latency_s=30" ""
condition netem_20ms "" "--delay 20ms"
condition netem_50ms_loss "" "--delay 50ms --jitter 10ms --loss 5%"
condition emulator_25s_down "--field downlink_latency_s=25" ""
condition live_baseline "" "" 500
condition live_netem_50ms "" "--delay 50ms" 500
