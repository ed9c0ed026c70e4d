#!/usr/bin/env bash
# Sourced by deploy/compose.sh and deploy/swarm.sh (from the repository's root): make_keystore,
# the stack's keystore ($keystore, default ./keystore) made, or brought up to date, with
# `couav security init` (the host's build/release/bin/couav, else `couav` on PATH, else the
# image $image's); it keeps every key and signs the permissions again, so that the grants of
# this couav reach an existing keystore. Each enclave is then given to the image's user 10001
# (its key stays 0600); the CA keys under private/ stay the host's alone (docs/SECURITY.md,
# "Keys on one host and on several").
keystore="${keystore:-${COUAV_KEYSTORE:-./keystore}}"
image="${image:-${COUAV_IMAGE:-couav:latest}}"

# The keystore made, or brought up to date.
make_keystore() {
  local couav=""
  if [ -x build/release/bin/couav ]; then couav=build/release/bin/couav
  elif command -v couav >/dev/null 2>&1; then couav="$(command -v couav)"
  fi
  local made=""
  [ -d "${keystore}/enclaves" ] || made=1
  mkdir -p "$keystore"
  local abs
  abs="$(cd "$keystore" && pwd)"
  if [ -n "$couav" ]; then
    "$couav" security init "$abs" >/dev/null
  else
    docker run --rm --network none --user "$(id -u):$(id -g)" -v "${abs}:/keys" "$image" \
      security init /keys >/dev/null
  fi
  # The enclaves to the image's user; the CA keys stay the host's.
  if [ "$(id -u)" -eq 0 ]; then
    chown -R 10001:10001 "${abs}/enclaves"
  else
    docker run --rm --network none --user 0:0 -v "${abs}/enclaves:/enclaves" \
      --entrypoint chown "$image" -R 10001:10001 /enclaves
  fi
  chmod 0700 "${abs}/private"
  [ -z "$made" ] || echo "$(basename "$0"): made the stack's keystore in ${keystore} (couav security init)" >&2
}

