#!/bin/bash
# Container healthcheck of a couav service (installed as /usr/local/bin/couav-healthcheck):
# healthy when grpc.health.v1.Health/Check answers SERVING and Lifecycle.GetState answers
# STATE_ACTIVE (health is SERVING as soon as the server listens; the service configures and
# activates itself just after).
#
#   couav-healthcheck [PORT]          (default 50051, on 127.0.0.1)
#
# With $COUAV_TLS_DIR set (compose's default: the control API speaks mutual TLS), the two calls
# are couavctl's (`health`, `state`) with the container's own identity, the one enclave under
# $COUAV_TLS_DIR/enclaves: 0.11 CPU seconds a probe, against 0.08 for the plaintext one below
# (docs/DEPLOYMENT.md). Without it, plaintext:
#
# `couav ctl --target 127.0.0.1:PORT health` and `... state` make the same two calls, but each
# start of the couav binary costs 0.3-0.9 CPU seconds (it maps and relocates libtorch and the
# other libraries): seven containers probing every 2 s saturated a 2-core machine and no probe
# finished within its timeout. So the two unary calls are spoken here directly: cleartext
# HTTP/2 with prior knowledge (as gRPC's insecure channels do) over bash's /dev/tcp, the
# requests' HPACK headers as literals, the replies found in the DATA frames: ~0.1 CPU seconds.
# When the reply cannot be read (not the expected framing), it falls back to `couavctl`
# (the gRPC client without libtorch).
set -u
port="${1:-50051}"

# Bytes as printf escapes (\xHH), appended to the variable named first; printf -v, no subshells.
bytes() {
  local -n out_=$1
  shift
  local b
  for b in "$@"; do printf -v out_ '%s\\x%02x' "$out_" "$b"; done
}
hpack_string() {  # an HPACK string literal: length, then the octets (no Huffman coding)
  local -n outs_=$1
  local text="$2" i
  bytes "$1" "${#text}"
  for ((i = 0; i < ${#text}; i++)); do printf -v outs_ '%s\\x%02x' "$outs_" "'${text:i:1}"; done
}
frame() {  # VAR type flags stream payload: a 9-byte frame header, then the payload
  local len=$((${#5} / 4))
  bytes "$1" $((len >> 16 & 255)) $((len >> 8 & 255)) $((len & 255)) "$2" "$3" 0 0 0 "$4"
  local -n outf_=$1
  outf_+="$5"
}
call() {  # VAR stream path: HEADERS (END_HEADERS) + DATA (END_STREAM, an empty message)
  local block="" data=""
  bytes block 0x83 0x86                              # :method POST, :scheme http (static)
  bytes block 0x04; hpack_string block "$3"          # :path, name from the static table
  bytes block 0x01; hpack_string block localhost     # :authority
  bytes block 0x0f 0x10; hpack_string block application/grpc  # content-type (index 31)
  bytes block 0x00; hpack_string block te; hpack_string block trailers
  frame "$1" 1 4 "$2" "$block"
  bytes data 0 0 0 0 0                               # uncompressed, length 0
  frame "$1" 0 1 "$2" "$data"
}

request='PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n'
frame request 4 0 0 ""                               # SETTINGS (defaults)
call request 1 /grpc.health.v1.Health/Check
call request 3 /couav.control.Lifecycle/GetState

fallback() {
  couavctl --target "127.0.0.1:${port}" health >/dev/null 2>&1 &&
    couavctl --target "127.0.0.1:${port}" state 2>/dev/null | grep -q STATE_ACTIVE &&
    { touch "$mark"; echo "SERVING, STATE_ACTIVE (couavctl)"; exit 0; }
  echo "not serving or not active (couavctl)"
  exit 1
}

# A success is remembered for COUAV_HEALTH_CACHE_S seconds (default 10): compose probes every
# 2 s so that a starting service is found healthy at once, and a healthy one need not be
# asked that often.
mark=/tmp/couav-healthy
if [ -f "$mark" ] && [ $(( $(date +%s) - $(stat -c %Y "$mark") )) -lt "${COUAV_HEALTH_CACHE_S:-10}" ]; then
  echo "SERVING, STATE_ACTIVE (cached)"
  exit 0
fi
rm -f "$mark"

if [ -n "${COUAV_TLS_DIR:-}" ]; then
  enclaves=("${COUAV_TLS_DIR}"/enclaves/*/)
  if [ "${#enclaves[@]}" -ne 1 ] || [ ! -d "${enclaves[0]}" ]; then
    echo "not checked: ${COUAV_TLS_DIR}/enclaves holds ${#enclaves[@]} enclaves, not this container's one"
    exit 1
  fi
  identity="$(basename "${enclaves[0]}")"
  ctl=(couavctl --target "127.0.0.1:${port}" --tls "$COUAV_TLS_DIR" --identity "$identity")
  if ! "${ctl[@]}" health >/dev/null 2>&1; then
    echo "not serving (couavctl health over TLS as ${identity})"
    exit 1
  fi
  if ! "${ctl[@]}" state 2>/dev/null | grep -q STATE_ACTIVE; then
    echo "serving, not active (couavctl state over TLS as ${identity})"
    exit 1
  fi
  touch "$mark"
  echo "SERVING, STATE_ACTIVE (TLS as ${identity})"
  exit 0
fi

if ! { exec 3<>"/dev/tcp/127.0.0.1/${port}"; } 2>/dev/null; then
  echo "not serving: no gRPC server on port ${port}"
  exit 1
fi
# shellcheck disable=SC2059  # the request is printf escapes by design
printf "$request" >&3
# Read until both replies are in (or 3 s): HTTP/2 keeps the connection open.
reply=""
for _ in $(seq 1 15); do
  reply+="$(timeout 0.2 cat <&3 | od -An -tx1 -v | tr -d ' \n')"
  case "$reply" in *0000000100000000020801*) ;; *) continue ;; esac
  grep -qE '0000000300[0-9a-f]{8}08' <<<"$reply" && break
done
exec 3>&-
# DATA frames of stream 1 and 3 (frame header: length, type 0, flags, stream id), then the
# 5-byte gRPC message prefix and the first protobuf field: 08 = field 1 as a varint.
health=$(grep -oE '[0-9a-f]{6}00[0-9a-f]{2}0000000100[0-9a-f]{8}08[0-9a-f]{2}' <<<"$reply" | head -1)
state=$(grep -oE '[0-9a-f]{6}00[0-9a-f]{2}0000000300[0-9a-f]{8}08[0-9a-f]{2}' <<<"$reply" | head -1)
if [ -z "$health" ] || [ -z "$state" ]; then
  fallback
fi
if [ "${health: -2}" != 01 ]; then
  echo "not serving (grpc.health.v1 status ${health: -2})"
  exit 1
fi
if [ "${state: -2}" != 03 ]; then
  echo "serving, not active (Lifecycle state ${state: -2})"
  exit 1
fi
touch "$mark"
echo "SERVING, STATE_ACTIVE"
