#!/usr/bin/env bash
# Makes the base image debian:bookworm-slim locally when the engine does not have it and no
# registry can be reached: a minbase bookworm tree from this machine's apt mirror
# with debootstrap, imported with `docker import`. Elsewhere `docker pull debian:bookworm-slim`
# gives the official image and this script is not needed; deploy/Dockerfile works on both.
#
#   deploy/make-base-image.sh [IMAGE]      # default debian:bookworm-slim; --force rebuilds it
#
# The mirror is the first Debian URI of /etc/apt/sources.list and /etc/apt/sources.list.d/*
# (one-line or deb822 format), else deb.debian.org; COUAV_DEBIAN_MIRROR overrides it.
# The image's apt sources are bookworm, bookworm-updates and bookworm-security of that mirror,
# as in the official image, so `apt-get install` inside a build gets the same versions as the
# host that built the binary.
set -euo pipefail

force=0
image="debian:bookworm-slim"
for a in "$@"; do
  case "$a" in
    --force) force=1 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) image="$a" ;;
  esac
done

if [ "$force" = 0 ] && docker image inspect "$image" >/dev/null 2>&1; then
  echo "make-base-image: ${image} is present" >&2
  exit 0
fi
if [ "$force" = 0 ] && timeout 10 docker pull -q "$image" >/dev/null 2>&1; then
  echo "make-base-image: pulled ${image}" >&2
  exit 0
fi
if ! command -v debootstrap >/dev/null; then
  echo "make-base-image: debootstrap is missing (deploy/install-docker.sh installs it)" >&2
  exit 1
fi

# The mirror the host's apt uses: "deb [opts] URI suite ..." lines or deb822 "URIs:" fields.
mirror="${COUAV_DEBIAN_MIRROR:-}"
security=""
if [ -z "$mirror" ]; then
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    while read -r uri; do
      case "$uri" in
        *security*) [ -n "$security" ] || security="$uri" ;;
        http*) [ -n "$mirror" ] || mirror="$uri" ;;
      esac
    done < <(sed -n -e 's/^[[:space:]]*URIs:[[:space:]]*//p' \
                    -e 's/^[[:space:]]*deb[[:space:]]\+\(\[[^]]*\][[:space:]]\+\)\{0,1\}\([^[:space:]]\+\).*/\2/p' "$f" |
             tr ' ' '\n' | sed '/^$/d')
  done
fi
mirror="${mirror:-http://deb.debian.org/debian}"
mirror="${mirror%/}"
if [ -z "$security" ]; then security="${mirror%/debian}/debian-security"; fi
security="${security%/}"

dir="$(mktemp -d /tmp/couav-rootfs.XXXXXX)"
trap 'rm -rf "$dir"' EXIT
start=$(date +%s)
echo "make-base-image: debootstrap --variant=minbase bookworm from ${mirror}" >&2
debootstrap --variant=minbase bookworm "$dir" "$mirror" >"$dir.log" 2>&1 || {
  tail -20 "$dir.log" >&2
  rm -f "$dir.log"
  exit 1
}
rm -f "$dir.log"

# What the official slim image has: deb822 sources with updates and security, no docs or man
# pages from later installs, no apt caches left behind.
rm -f "$dir/etc/apt/sources.list"
cat >"$dir/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: ${mirror}
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${security}
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
cat >"$dir/etc/dpkg/dpkg.cfg.d/docker-slim" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
EOF
cat >"$dir/etc/apt/apt.conf.d/docker-clean" <<'EOF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
EOF
echo 'APT::Install-Recommends "false";' >"$dir/etc/apt/apt.conf.d/docker-no-recommends"
rm -rf "$dir"/var/cache/apt/archives/*.deb "$dir"/var/lib/apt/lists/* "$dir"/usr/share/man/*

tar -C "$dir" --numeric-owner -c . |
  docker import --change 'CMD ["bash"]' --change 'ENV LANG=C.UTF-8' - "$image" >/dev/null
echo "make-base-image: ${image} imported in $(( $(date +%s) - start )) s" \
     "($(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1/1e6}'))" >&2
