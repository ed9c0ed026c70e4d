# The couav runtime image: one binary for every service (couav fleet_sim | station_agent |
# satellite_link | metrics_collector | ctl), built once on the host, plus the Debian bookworm
# runtime libraries it links and the Fast DDS profiles. Nothing is compiled here.
#
# Build it from the top of the source tree after building the project (scripts/build.sh
# release, on Debian 12 so the library versions match):
#
#   docker build -f deploy/Dockerfile -t couav:latest .
#
# Where no registry is reachable, deploy/make-base-image.sh makes debian:bookworm-slim first.
# The build context is only what .dockerignore lets through (the binary and deploy/).
FROM debian:bookworm-slim

# The binary's NEEDED libraries by package (ldd + dpkg -S on build/release/bin/couav):
#   libtorch1.13 (libtorch, libtorch_cpu, libc10)   libfastrtps2.9, libfastcdr1 (Fast DDS)
#   libgrpc++1.51, libgrpc29 (gRPC + reflection)    libprotobuf32, libabsl20220623
#   libyaml-cpp0.7                                   libsqlite3-0 (metrics store)
#   coinor-libcbc3, coinor-libclp1, coinor-libcoinutils3v5 (the exact MILP planner)
#   libssl3 (libcrypto: the keystore of `couav security init`)
# libopenblas0-pthread: libtorch links libblas.so.3, which is the reference BLAS (ten times
# slower) unless OpenBLAS provides the alternative. iproute2: `tc netem` for
# deploy/netem.sh (run by its short-lived helper container, the one that gets NET_ADMIN, in
# the target's network namespace; no service holds that capability). fastdds-tools:
# fast-discovery-server, the Discovery Server of deploy/compose.discovery.yaml.
# deploy/build-image.sh derives the list from the binary again and passes it as this build
# argument when it differs (a library added to the build), with a warning to update it here.
ARG COUAV_RUNTIME_PACKAGES="libtorch1.13 libopenblas0-pthread libfastrtps2.9 libfastcdr1 \
    libgrpc++1.51 libgrpc29 libprotobuf32 libabsl20220623 libyaml-cpp0.7 libsqlite3-0 \
    coinor-libcbc3 coinor-libclp1 coinor-libcoinutils3v5 libssl3 iproute2 fastdds-tools"
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      ${COUAV_RUNTIME_PACKAGES} \
 && rm -rf /var/lib/apt/lists/*

# The services run as this fixed unprivileged user, never as root (docs/SECURITY.md,
# "Containers"): uid/gid 10001, outside the range a host's own accounts use, so that a file the
# container writes on a bind mount belongs to no host user. The results folder is its own
# before the VOLUME line below, so a new named or anonymous volume there is created with that
# owner (Docker copies the folder's owner and mode into an empty volume) and is writable by it.
# HOME is that folder too (the only writable place besides the tmpfs /tmp in compose.yaml).
RUN groupadd --system --gid 10001 couav \
 && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/couav --no-create-home \
      --shell /usr/sbin/nologin couav \
 && install -d -o 10001 -g 10001 -m 0750 /var/lib/couav

COPY deploy/dds/profiles.xml /usr/local/share/couav/dds/profiles.xml
COPY deploy/healthcheck.sh /usr/local/bin/couav-healthcheck
ARG COUAV_BINARY=build/release/bin/couav
COPY ${COUAV_BINARY} /usr/local/bin/couav
# The gRPC client without libtorch, for the runner (`couav ctl` loads libtorch on every call).
ARG COUAV_CTL_BINARY=build/release/bin/couavctl
COPY ${COUAV_CTL_BINARY} /usr/local/bin/couavctl

# Numeric, so that a runtime can check it is not root without reading /etc/passwd.
USER 10001:10001

# Every library resolves, OpenBLAS is the libblas.so.3 in use, and the binary starts (as the
# unprivileged user).
RUN set -e; \
    if ldd /usr/local/bin/couav | grep "not found"; then exit 1; fi; \
    readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3 | grep -q openblas; \
    couav config >/dev/null; \
    couavctl --help >/dev/null

# Inside containers Fast DDS must not use shared memory (it silently drops data across
# containers): UDPv4 only. compose.yaml sets both again from the environment.
ENV COUAV_DDS_PROFILES=/usr/local/share/couav/dds/profiles.xml \
    COUAV_DDS_PROFILE=couav_participant_udp
VOLUME /var/lib/couav
WORKDIR /var/lib/couav
ENTRYPOINT ["couav"]
CMD ["--help"]
