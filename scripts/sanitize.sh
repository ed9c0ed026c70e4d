#!/usr/bin/env bash
# Builds one sanitizer preset (asan: AddressSanitizer + UndefinedBehaviorSanitizer; tsan:
# ThreadSanitizer) and runs the unit and integration tests under it, with the preset's canaries
# (deliberate bugs that pass only when reported, so a sanitizer that is not live fails the run).
# Suppressions: tests/sanitizers/<preset>.supp, each entry naming third-party frames only,
# with its reason (docs/CONTRIBUTING.md). Extra arguments go to ctest.
#
# usage: scripts/sanitize.sh asan|tsan [ctest arguments]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
preset="${1:?usage: scripts/sanitize.sh asan|tsan [ctest arguments]}"
shift
case "${preset}" in asan|tsan) ;; *) echo "sanitize.sh: unknown preset ${preset}" >&2; exit 2 ;; esac
"${root}/scripts/build.sh" "${preset}"
cd "${root}"
supp="${root}/tests/sanitizers"
# halt_on_error: the first report fails the test that made it.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=0:suppressions=${supp}/asan.supp"
export LSAN_OPTIONS="suppressions=${supp}/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=${supp}/ubsan.supp"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=${supp}/tsan.supp:history_size=4"
# Sanitized code runs 5-15x slower: a control RPC that takes milliseconds can pass the 5 s
# default deadline when two experiment units start at once (seen under TSan).
export COUAV_GRPC_TIMEOUT_MS=60000
jobs="$(nproc)"
excluded=()
secured='^(DdsSecurity|SecuredRun)\.'
# Not in this stage: the fault tests (faults_test: seven sanitized processes per test, killed
# and started again, minutes each; the CI budget). The replays' core runs here (replay_test);
# the services' part by hand: scripts/sanitize.sh tsan -R '^Faults\.' (docs/CONTRIBUTING.md).
faults='|Faults'
if [ "$*" != "" ]; then faults=''; fi  # a caller's own selection decides
if [ "${preset}" = tsan ]; then
  jobs=1  # one at a time: TSan's shadow memory is 5-10x
  # Not under TSan: the DDS Security tests and the gRPC TLS tests. Fast DDS 2.9.1's security
  # code races on its receive threads (a std::string of the participant written by two of
  # them), and gRPC 1.51's TLS channel copies a string between its threads, both in frames with
  # no symbol, so no suppression can name them without hiding every race under a Fast DDS or
  # gRPC callback, ours included (docs/CONTRIBUTING.md, "Sanitizers"). They run under ASan.
  excluded=(-E "^(DdsSecurity|SecuredRun|GrpcTls|ControlTls${faults})\\.")
else
  excluded=(-E "^(DdsSecurity|SecuredRun${faults})\\.")  # the first two run below
fi
# The canaries (label canary) pass only when the sanitizer reports their deliberate bug.
ctest --preset "${preset}" -L 'unit|integration|canary' -j "${jobs}" "${excluded[@]}" "$@"
if [ "${preset}" = asan ]; then
  # The DDS Security tests once more with the slow unwinder: Fast DDS 2.9.1 leaks the peer
  # certificates it parses in a handshake that fails, and the fast unwinder stops inside
  # libcrypto (no frame pointers), before the Fast DDS frame that lsan.supp names.
  ASAN_OPTIONS="${ASAN_OPTIONS}:fast_unwind_on_malloc=0" \
    ctest --preset asan -L 'unit|integration' -j "${jobs}" -R "${secured}" "$@"
fi
