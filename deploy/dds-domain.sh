# Sourced by the scripts that bring a compose stack up on this host (tests/e2e/compose_test.sh,
# deploy/netem-experiment.sh): reserve_dds_domain exports COUAV_DDS_DOMAIN, a DDS domain of the
# stack's own, reserved machine-wide as couav's processes do (an flock on
# /tmp/couav-dds-domain-N.lock, held by the calling shell until it exits), from 201 up: apart
# from the embedded runs' and the tests' domains, so no participant on the host meets the
# containers'. Exits the calling script when every domain of 201..232 is taken.
# shellcheck shell=bash
reserve_dds_domain() {
  unset COUAV_DDS_DOMAIN
  local d
  for d in $(seq 201 232); do
    exec {couav_domain_lock}>"/tmp/couav-dds-domain-${d}.lock"
    if flock -n "$couav_domain_lock"; then
      export COUAV_DDS_DOMAIN="$d"
      return 0
    fi
    exec {couav_domain_lock}>&-
  done
  echo "no free DDS domain in 201..232" >&2
  exit 1
}
