#!/usr/bin/env bash
# The seven services as secured processes on loopback (DDS Security and mutual TLS), started
# together N times; each time one masac evaluation episode through couavctl. Prints per run
# whether it completed, its wall time and which services started again after a stalled
# DDS Security handshake (docs/SECURITY.md, "A handshake that never ends"). By hand, on a quiet
# machine; each run takes a few seconds (over 10 s when a service starts again).
#
#   bench/secured_processes.sh [RUNS] [KEYSTORE]     (10; a fresh one under /tmp)
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${root}/build/release/bin"
runs="${1:-10}"
work="$(mktemp -d /tmp/couav-secured.XXXXXX)"
keys="${2:-${work}/keys}"
trap 'pkill -f "couav .* --security ${keys} " 2>/dev/null; rm -rf "$work"' EXIT
"${bin}/couav" security init "$keys" >/dev/null
domain_base=$((180 + $$ % 20))
for r in $(seq 1 "$runs"); do
  d=$((domain_base + r % 20))
  dir="${work}/run${r}"
  mkdir -p "$dir"
  common=(--domain "$d" --security "$keys" --tls "$keys" --set world.num_tasks=40)
  "${bin}/couav" fleet_sim --grpc 127.0.0.1:51051 "${common[@]}" >"${dir}/fleet.log" 2>&1 &
  "${bin}/couav" satellite_link --grpc 127.0.0.1:51052 "${common[@]}" >"${dir}/link.log" 2>&1 &
  "${bin}/couav" metrics_collector --grpc 127.0.0.1:51053 --http 127.0.0.1:0 --db :memory: \
    "${common[@]}" >"${dir}/metrics.log" 2>&1 &
  for g in 0 1 2 3; do
    "${bin}/couav" station_agent --station "$g" --method masac --grpc "127.0.0.1:5106${g}" \
      "${common[@]}" >"${dir}/station_${g}.log" 2>&1 &
  done
  ctl=("${bin}/couavctl" --tls "$keys" --target 127.0.0.1:51051)
  "${ctl[@]}" health >/dev/null 2>&1
  t0=$(date +%s.%N)
  "${ctl[@]}" start --method masac --episodes 0 --eval-episodes 1 --run-id "r${r}" >/dev/null 2>&1
  "${ctl[@]}" wait --quiet >"${dir}/wait.log" 2>&1
  rc=$?
  again="$(grep -l "started again" "${dir}"/*.log | xargs -r -n1 basename | sed 's/\.log$//' | tr '\n' ' ')"
  printf 'run %d: %s in %s s; started again: %s\n' "$r" "$([ $rc = 0 ] && echo done || echo FAILED)" \
    "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')" "${again:-none}"
  [ $rc = 0 ] || grep -h "failed" "${dir}/wait.log" | head -1
  pkill -f "couav .* --domain ${d} " 2>/dev/null
  wait 2>/dev/null
done
