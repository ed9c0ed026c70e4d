# couav on a Docker swarm (`docker stack deploy`): the services of compose.yaml, one task each,
# on an attachable overlay network, with what swarm mode has in place of compose's options.
# deploy/swarm.sh drives it (docs/DEPLOYMENT.md, "On a swarm"):
#
#   deploy/swarm.sh up        # swarm init if needed, node labels, keystore, stack deploy
#   deploy/swarm.sh run       # compose's runner on the overlay: an experiment through couavctl
#   deploy/swarm.sh down      # the stack and its secrets and configs removed
#
# What differs from compose.yaml, and why:
# - Discovery: multicast does not cross an overlay network, and Fast DDS 2.9 cannot combine the
#   Discovery Server with DDS Security, so every participant announces itself by unicast to the
#   others' service names ($COUAV_DDS_PEERS; a node remakes its participant for a name it had
#   to leave out, docs/DEPLOYMENT.md). endpoint_mode dnsrr: a
#   service's name resolves to its task's address (this kernel has no IPVS, so swarm's virtual
#   IPs and routing mesh do not work here), and published ports are host-mode ones.
# - No encrypted overlay (no ESP in this kernel): DDS Security and gRPC mutual TLS carry the
#   encryption, as on compose's bridge.
# - Keys as secrets: each service gets only its own identity's key, certificate and signed
#   permissions, plus the CA certificates and the governance, at /keys/enclaves/<identity>/,
#   owned by the image's user and 0400. The XML profiles and the configuration are configs.
# - Hardening: read-only root filesystem, a /tmp tmpfs, user 10001, every capability dropped,
#   memory limits. `docker stack deploy` has no security_opt (no-new-privileges) and no
#   pids_limit in Docker 20.10: docs/DEPLOYMENT.md lists what `docker inspect` shows of a task.
# - Ordering: stack deploy ignores depends_on; the services wait for each other themselves
#   (fleet_sim's checked start, the stations' configure) and restart_policy starts a failed
#   task again.
# - Placement: fleet_sim and the collector on the node labelled couav.results=true (the
#   results volume is a node's local volume: the collector's database, the exports and
#   fleet_sim's run record); the others where the fewest tasks run (x-station-deploy says why
#   not a spread preference).
#
# Environment: as compose.yaml's (COUAV_IMAGE, COUAV_METHOD, COUAV_SEED, COUAV_DDS_DOMAIN,
# COUAV_STEP_DEADLINE_MS, COUAV_MEM_LIMIT, COUAV_STATION_MEM_LIMIT), and COUAV_KEYSTORE (an
# absolute path, set by swarm.sh), COUAV_CONFIG (absolute), COUAV_FLEET_PORT and
# COUAV_METRICS_GRPC_PORT, COUAV_METRICS_HTTP_PORT (host-mode ports: 50051, 50052, 9464).
version: "3.8"

x-couav: &couav
  image: ${COUAV_IMAGE:-couav:latest}
  user: "10001:10001"
  read_only: true
  cap_drop: [ALL]
  volumes: &couav-volumes
    - {type: tmpfs, target: /tmp, tmpfs: {size: 16777216}}
  environment: &couav-env
    COUAV_DDS_DOMAIN: ${COUAV_DDS_DOMAIN:-0}
    COUAV_DDS_PROFILE: couav_participant_udp
    COUAV_DDS_PROFILES: /etc/couav/profiles.xml
    COUAV_DDS_PEERS: fleet_sim,satellite_link,metrics_collector,station_0,station_1,station_2,station_3
    # Not waited for: swarm puts a task in its service's DNS only once it is healthy, which it
    # cannot be while its participant waits. A name left out that resolves later and stays
    # silent makes the node remake its participant (docs/DEPLOYMENT.md, "Discovery by name").
    COUAV_DDS_PEERS_TIMEOUT_MS: "0"
    COUAV_GRPC_TIMEOUT_MS: ${COUAV_GRPC_TIMEOUT_MS:-60000}
    COUAV_SECURITY_DIR: /keys
    COUAV_TLS_DIR: /keys
  healthcheck:
    test: ["CMD", "couav-healthcheck", "50051"]
    interval: 2s
    timeout: 10s
    retries: 30
    start_period: 5s
  stop_grace_period: 20s
  networks: [couav]
  configs:
    - {source: profiles, target: /etc/couav/profiles.xml, uid: "10001", gid: "10001", mode: 0444}
    - {source: config, target: /etc/couav/config.yaml, uid: "10001", gid: "10001", mode: 0444}

x-deploy: &deploy
  endpoint_mode: dnsrr
  replicas: 1
  restart_policy: {condition: any, delay: 2s}
  resources:
    limits: {memory: "${COUAV_MEM_LIMIT:-384m}"}

x-on-results-node: &on-results-node
  <<: *deploy
  placement:
    constraints: [node.labels.couav.results == true]

# No placement preference: swarm's `spread` balances the tasks of one service, and each station
# is a service of its own (its own identity's secrets), so a spread over couav.zone would put
# every station in whichever zone comes first (seen: all four on one of three nodes). Without
# it the scheduler puts each task on the node running the fewest tasks, which spreads them.
x-station-deploy: &station-deploy
  <<: *deploy
  resources:
    limits: {memory: "${COUAV_STATION_MEM_LIMIT:-1g}"}

# A secret mounted in an identity's enclave, readable by the image's user only.
x-ca: &ca {uid: "10001", gid: "10001", mode: 0400}

services:
  fleet_sim:
    <<: *couav
    command: [fleet_sim, --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --data-dir, /var/lib/couav,
              --step-deadline-ms, "${COUAV_STEP_DEADLINE_MS:-30000}"]
    volumes:
      - {type: tmpfs, target: /tmp, tmpfs: {size: 16777216}}
      - {type: volume, source: results, target: /var/lib/couav}
    ports:
      - {target: 50051, published: "${COUAV_FLEET_PORT:-50051}", protocol: tcp, mode: host}
    deploy: *on-results-node
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/fleet_sim/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/fleet_sim/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/fleet_sim/governance.p7s}
      - {<<: *ca, source: fleet_sim_cert, target: /keys/enclaves/fleet_sim/cert.pem}
      - {<<: *ca, source: fleet_sim_key, target: /keys/enclaves/fleet_sim/key.pem}
      - {<<: *ca, source: fleet_sim_permissions, target: /keys/enclaves/fleet_sim/permissions.p7s}

  satellite_link:
    <<: *couav
    command: [satellite_link, --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}"]
    deploy: *deploy
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/satellite_link/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/satellite_link/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/satellite_link/governance.p7s}
      - {<<: *ca, source: satellite_link_cert, target: /keys/enclaves/satellite_link/cert.pem}
      - {<<: *ca, source: satellite_link_key, target: /keys/enclaves/satellite_link/key.pem}
      - {<<: *ca, source: satellite_link_permissions, target: /keys/enclaves/satellite_link/permissions.p7s}

  metrics_collector:
    <<: *couav
    command: [metrics_collector, --grpc, "0.0.0.0:50051", --http, "0.0.0.0:9464",
              --db, /var/lib/couav/metrics.sqlite, --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}"]
    volumes:
      - {type: tmpfs, target: /tmp, tmpfs: {size: 16777216}}
      - {type: volume, source: results, target: /var/lib/couav}
    ports:
      - {target: 50051, published: "${COUAV_METRICS_GRPC_PORT:-50052}", protocol: tcp, mode: host}
      - {target: 9464, published: "${COUAV_METRICS_HTTP_PORT:-9464}", protocol: tcp, mode: host}
    deploy: *on-results-node
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/metrics_collector/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/metrics_collector/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/metrics_collector/governance.p7s}
      - {<<: *ca, source: metrics_collector_cert, target: /keys/enclaves/metrics_collector/cert.pem}
      - {<<: *ca, source: metrics_collector_key, target: /keys/enclaves/metrics_collector/key.pem}
      - {<<: *ca, source: metrics_collector_permissions, target: /keys/enclaves/metrics_collector/permissions.p7s}

  station_0: &station_0
    <<: *couav
    command: [station_agent, --station, "0", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_0.ckpt]
    volumes:
      - {type: tmpfs, target: /tmp, tmpfs: {size: 16777216}}
      - {type: volume, source: results, target: /var/lib/couav}
    deploy: *station-deploy
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/station_agent_0/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/station_agent_0/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/station_agent_0/governance.p7s}
      - {<<: *ca, source: station_agent_0_cert, target: /keys/enclaves/station_agent_0/cert.pem}
      - {<<: *ca, source: station_agent_0_key, target: /keys/enclaves/station_agent_0/key.pem}
      - {<<: *ca, source: station_agent_0_permissions, target: /keys/enclaves/station_agent_0/permissions.p7s}
  station_1:
    <<: *station_0
    command: [station_agent, --station, "1", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_1.ckpt]
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/station_agent_1/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/station_agent_1/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/station_agent_1/governance.p7s}
      - {<<: *ca, source: station_agent_1_cert, target: /keys/enclaves/station_agent_1/cert.pem}
      - {<<: *ca, source: station_agent_1_key, target: /keys/enclaves/station_agent_1/key.pem}
      - {<<: *ca, source: station_agent_1_permissions, target: /keys/enclaves/station_agent_1/permissions.p7s}
  station_2:
    <<: *station_0
    command: [station_agent, --station, "2", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_2.ckpt]
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/station_agent_2/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/station_agent_2/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/station_agent_2/governance.p7s}
      - {<<: *ca, source: station_agent_2_cert, target: /keys/enclaves/station_agent_2/cert.pem}
      - {<<: *ca, source: station_agent_2_key, target: /keys/enclaves/station_agent_2/key.pem}
      - {<<: *ca, source: station_agent_2_permissions, target: /keys/enclaves/station_agent_2/permissions.p7s}
  station_3:
    <<: *station_0
    command: [station_agent, --station, "3", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_3.ckpt]
    secrets:
      - {<<: *ca, source: identity_ca, target: /keys/enclaves/station_agent_3/identity_ca.cert.pem}
      - {<<: *ca, source: permissions_ca, target: /keys/enclaves/station_agent_3/permissions_ca.cert.pem}
      - {<<: *ca, source: governance, target: /keys/enclaves/station_agent_3/governance.p7s}
      - {<<: *ca, source: station_agent_3_cert, target: /keys/enclaves/station_agent_3/cert.pem}
      - {<<: *ca, source: station_agent_3_key, target: /keys/enclaves/station_agent_3/key.pem}
      - {<<: *ca, source: station_agent_3_permissions, target: /keys/enclaves/station_agent_3/permissions.p7s}

networks:
  couav:
    driver: overlay
    attachable: true
    name: ${COUAV_SWARM_NETWORK:-couav-swarm}

volumes:
  results: {}

configs:
  profiles: {file: "${COUAV_PROFILES:-./dds/profiles.xml}"}
  config: {file: "${COUAV_CONFIG:-../config/default.yaml}"}

# Made by `couav security init` (deploy/swarm.sh up); one secret a file.
secrets:
  identity_ca: {file: "${COUAV_KEYSTORE}/public/identity_ca.cert.pem"}
  permissions_ca: {file: "${COUAV_KEYSTORE}/public/permissions_ca.cert.pem"}
  governance: {file: "${COUAV_KEYSTORE}/enclaves/fleet_sim/governance.p7s"}
  fleet_sim_cert: {file: "${COUAV_KEYSTORE}/enclaves/fleet_sim/cert.pem"}
  fleet_sim_key: {file: "${COUAV_KEYSTORE}/enclaves/fleet_sim/key.pem"}
  fleet_sim_permissions: {file: "${COUAV_KEYSTORE}/enclaves/fleet_sim/permissions.p7s"}
  satellite_link_cert: {file: "${COUAV_KEYSTORE}/enclaves/satellite_link/cert.pem"}
  satellite_link_key: {file: "${COUAV_KEYSTORE}/enclaves/satellite_link/key.pem"}
  satellite_link_permissions: {file: "${COUAV_KEYSTORE}/enclaves/satellite_link/permissions.p7s"}
  metrics_collector_cert: {file: "${COUAV_KEYSTORE}/enclaves/metrics_collector/cert.pem"}
  metrics_collector_key: {file: "${COUAV_KEYSTORE}/enclaves/metrics_collector/key.pem"}
  metrics_collector_permissions: {file: "${COUAV_KEYSTORE}/enclaves/metrics_collector/permissions.p7s"}
  station_agent_0_cert: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_0/cert.pem"}
  station_agent_0_key: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_0/key.pem"}
  station_agent_0_permissions: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_0/permissions.p7s"}
  station_agent_1_cert: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_1/cert.pem"}
  station_agent_1_key: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_1/key.pem"}
  station_agent_1_permissions: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_1/permissions.p7s"}
  station_agent_2_cert: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_2/cert.pem"}
  station_agent_2_key: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_2/key.pem"}
  station_agent_2_permissions: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_2/permissions.p7s"}
  station_agent_3_cert: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_3/cert.pem"}
  station_agent_3_key: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_3/key.pem"}
  station_agent_3_permissions: {file: "${COUAV_KEYSTORE}/enclaves/station_agent_3/permissions.p7s"}
