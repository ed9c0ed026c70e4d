# Override of compose.yaml: Fast DDS discovery through a Discovery Server instead of multicast,
# for networks where multicast does not pass (several hosts, overlay networks). Every
# participant takes the profile couav_participant_client of deploy/dds/profiles.xml and
# contacts the server at $COUAV_DDS_DISCOVERY_SERVER (default discovery:11811, the service
# below; a host name is resolved). The server is `fast-discovery-server -i 0` from
# fastdds-tools (in the image), GUID prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41 as the
# profile expects; `couav`'s profile `discovery_server` is the equivalent in XML.
#
#   deploy/compose.sh -f compose.yaml -f deploy/compose.discovery.yaml up --exit-code-from runner
#
# Across hosts: run the server on one host (this file's `discovery` service publishes UDP
# 11811), set COUAV_DDS_DISCOVERY_SERVER=<that host>:11811 for the services on every host, and
# give the containers addresses the other hosts can reach (network_mode: host, or an overlay
# network): the locators a participant announces are its container's addresses.
#
# The server is hardened as compose.yaml's services are (docs/SECURITY.md, "Containers"): the
# image's unprivileged user, no capability, no-new-privileges, a read-only root filesystem
# with a tmpfs /tmp, memory and pids limits (a YAML anchor does not reach across files, so the
# keys are repeated here); the services below keep compose.yaml's.
# DDS Security off: Fast DDS 2.9 cannot combine its Discovery Server with DDS Security (2.10
# can); the control APIs keep mutual TLS (docs/SECURITY.md).
x-discovery-client: &client
  environment:
    COUAV_SECURITY_DIR: ""
    COUAV_DDS_PROFILE: couav_participant_client
    COUAV_DDS_DISCOVERY_SERVER: ${COUAV_DDS_DISCOVERY_SERVER:-discovery:11811}
  depends_on:
    discovery: {condition: service_started}

services:
  discovery:
    image: ${COUAV_IMAGE:-couav:latest}
    entrypoint: [fast-discovery-server]
    command: [-i, "0", -l, "0.0.0.0", -p, "11811"]
    user: "10001:10001"
    read_only: true
    tmpfs:
      - /tmp:size=16m,mode=1777,noexec,nosuid,nodev
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    mem_limit: ${COUAV_DISCOVERY_MEM_LIMIT:-64m}
    memswap_limit: ${COUAV_DISCOVERY_MEM_LIMIT:-64m}
    pids_limit: 64  # measured: 4 MiB, 9 tasks (docs/DEPLOYMENT.md)
    ports:
      - "${COUAV_DISCOVERY_PUBLISH:-127.0.0.1}:${COUAV_DISCOVERY_PORT-11811}:11811/udp"
    networks: [couav]
  fleet_sim: *client
  satellite_link: *client
  metrics_collector: *client
  station_0: *client
  station_1: *client
  station_2: *client
  station_3: *client
  station_central: *client
  # The runner speaks only gRPC.
