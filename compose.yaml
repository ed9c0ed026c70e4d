# couav in containers: one container per service, all from the runtime image of
# deploy/Dockerfile, on one bridge network, plus a one-shot `runner` that drives an experiment
# through the gRPC client (couav ctl). docs/DEPLOYMENT.md explains it; in short:
#
#   scripts/build.sh release && deploy/install-docker.sh && deploy/build-image.sh
#   deploy/compose.sh up --exit-code-from runner          # COUAV_METHOD, COUAV_SEED, ... below
#   deploy/compose.sh down -v
#
# Works with the `docker compose` plugin and with Debian's docker-compose 1.29.
#
# Environment (defaults in .env; the shell's environment wins):
#   COUAV_METHOD         method of the station agents and of the run (couav-pro)
#   COUAV_EPISODES, COUAV_EVAL_EPISODES, COUAV_SEED, COUAV_RUN_ID   the runner's experiment
#   COUAV_DDS_DOMAIN     DDS domain id of every participant (0)
#   COUAV_DDS_PROFILE    participant profile (couav_participant_udp: UDPv4 only; shared memory
#                        silently loses data across containers)
#   COUAV_CONFIG         the configuration file every service is given (config/default.yaml)
#   COUAV_IMAGE          the image (couav:latest)
#   COUAV_STEP_DEADLINE_MS  how long a step waits for a station (30000: a killed one is started
#                        again and its episode played again, docs/RELIABILITY.md)
#   COUAV_PUBLISH        host address the fleet_sim and collector ports are published on
#                        (127.0.0.1); COUAV_FLEET_PORT, COUAV_METRICS_GRPC_PORT,
#                        COUAV_METRICS_HTTP_PORT the host ports (50051, 50052, 9464; empty:
#                        any free port)
# Profiles (COMPOSE_PROFILES, default distributed in .env):
#   distributed  station_0..station_3 (couav-pro, masac: one agent per station)
#   central      station_central, one `station_agent --central` (sac, dqn, ga, rnd, greedy,
#                alns): COMPOSE_PROFILES=central COUAV_METHOD=sac COUAV_EPISODES=2 ...
#   monitoring   prometheus (Debian's, deploy/prometheus/Dockerfile, built by `up --build` or
#                `build prometheus`), scraping metrics_collector:9464/metrics with
#                deploy/prometheus.yml; its UI on COUAV_PROMETHEUS_PORT (9090)
#   COUAV_KEYSTORE       the keystore on the host (./keystore): deploy/compose.sh makes it with
#                        `couav security init` before the first `up`; each container gets only
#                        its own enclave, read-only, at /keys/enclaves/<identity>
#
# Security (docs/SECURITY.md): on. Every participant uses DDS Security with its own identity
# (authenticated, access-controlled, encrypted topics) and every control API mutual TLS (only
# the runner's and the host's `ctl` identity, and the service itself, may call it).
# COUAV_DDS_SECURITY_DIR= (empty) turns DDS Security off (deploy/compose.discovery.yaml does:
# Fast DDS 2.9 cannot combine its Discovery Server with DDS Security); gRPC keeps mutual TLS.
#
# Multi-host / no multicast: add deploy/compose.discovery.yaml (Fast DDS Discovery Server).
# Real packet delay between containers: deploy/netem.sh (a short-lived helper container in
# the target's network namespace holds NET_ADMIN for the one `tc` call; no service does).
#
# Hardening (docs/SECURITY.md, "Containers"; figures in docs/DEPLOYMENT.md): every service runs
# as the image's unprivileged user 10001, with no capability at all, no-new-privileges, a
# read-only root filesystem (writable: the tmpfs /tmp for the healthcheck's mark, the results
# volume for the collector's database and exports, the stations' checkpoints and fleet_sim's
# run record, Docker's own /dev/shm), and memory and pids
# limits from measured use (COUAV_MEM_LIMIT, COUAV_STATION_MEM_LIMIT and
# COUAV_PROMETHEUS_MEM_LIMIT override the memory ones).

# What every container of the stack gets, prometheus too (which keeps its image's own user).
x-hardening: &hardening
  read_only: true
  tmpfs:
    - /tmp:size=16m,mode=1777,noexec,nosuid,nodev
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]
  pids_limit: 256  # a number: docker-compose 1.29 refuses a string (so no ${VAR} here)

x-couav: &couav
  <<: *hardening
  image: ${COUAV_IMAGE:-couav:latest}
  # The image's USER, stated again so that an image built without it still does not run as root.
  user: "10001:10001"
  # fleet_sim, satellite_link, metrics_collector: at most 88 MiB measured, the runner 3 MiB;
  # pids: 25-28 at the peak on 2 cores, one more per core. memswap_limit equal: no swap.
  mem_limit: ${COUAV_MEM_LIMIT:-384m}
  memswap_limit: ${COUAV_MEM_LIMIT:-384m}
  build:
    context: .
    dockerfile: deploy/Dockerfile
  environment: &couav-env
    COUAV_DDS_DOMAIN: ${COUAV_DDS_DOMAIN:-0}
    COUAV_DDS_PROFILE: ${COUAV_DDS_PROFILE:-couav_participant_udp}
    COUAV_DDS_PROFILES: /usr/local/share/couav/dds/profiles.xml
    COUAV_DDS_DISCOVERY_SERVER: ${COUAV_DDS_DISCOVERY_SERVER:-}
    # Deadline of the gRPC client calls, the services' own configure call included: building
    # a learner while six other containers start on two cores takes longer than the 5 s default.
    COUAV_GRPC_TIMEOUT_MS: ${COUAV_GRPC_TIMEOUT_MS:-60000}
    # The keystore inside every container (only the container's own enclave is mounted there).
    COUAV_SECURITY_DIR: ${COUAV_DDS_SECURITY_DIR-/keys}
    COUAV_TLS_DIR: /keys
  # grpc.health.v1 Check SERVING and Lifecycle.GetState ACTIVE (the service configures and
  # activates itself just after its server answers): deploy/healthcheck.sh, `couavctl health`
  # and `couavctl state` over mutual TLS with the container's own identity (couavctl: the
  # client without libtorch; 0.11 CPU seconds a probe, docs/DEPLOYMENT.md).
  healthcheck:
    test: ["CMD", "couav-healthcheck", "50051"]
    interval: 2s
    timeout: 10s
    retries: 30
    start_period: 5s
  stop_grace_period: 20s
  # A service that dies is started again (docs/RELIABILITY.md): a station takes its run up from
  # its checkpoint on the results volume, fleet_sim resumes its run from its run record there,
  # and the run goes on with the rounds of an undisturbed one. `docker compose stop` still stops.
  restart: unless-stopped
  networks: [couav]

# A station agent (or the central one) holds its learner and replay buffer: 240-259 MiB
# measured, a planner 70 MiB (docs/DEPLOYMENT.md).
x-station: &station
  <<: *couav
  profiles: [distributed]
  mem_limit: ${COUAV_STATION_MEM_LIMIT:-1g}
  memswap_limit: ${COUAV_STATION_MEM_LIMIT:-1g}

services:
  fleet_sim:
    <<: *couav
    # A step waits 30 s for a station: long enough for a killed one to be started again and
    # take its run up, so that the episode is played again rather than its decisions missed.
    command: [fleet_sim, --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --data-dir, /var/lib/couav,
              --step-deadline-ms, "${COUAV_STEP_DEADLINE_MS:-30000}"]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/fleet_sim:/keys/enclaves/fleet_sim:ro
      - results:/var/lib/couav
    ports:
      - "${COUAV_PUBLISH:-127.0.0.1}:${COUAV_FLEET_PORT-50051}:50051"

  satellite_link:
    <<: *couav
    command: [satellite_link, --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}"]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/satellite_link:/keys/enclaves/satellite_link:ro

  metrics_collector:
    <<: *couav
    command: [metrics_collector, --grpc, "0.0.0.0:50051", --http, "0.0.0.0:9464",
              --db, /var/lib/couav/metrics.sqlite, --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}"]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/metrics_collector:/keys/enclaves/metrics_collector:ro
      - results:/var/lib/couav
    ports:
      - "${COUAV_PUBLISH:-127.0.0.1}:${COUAV_METRICS_GRPC_PORT-50052}:50051"
      - "${COUAV_PUBLISH:-127.0.0.1}:${COUAV_METRICS_HTTP_PORT-9464}:9464"

  station_0:
    <<: *station
    command: [station_agent, --station, "0", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_0.ckpt]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/station_agent_0:/keys/enclaves/station_agent_0:ro
      - results:/var/lib/couav
  station_1:
    <<: *station
    command: [station_agent, --station, "1", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_1.ckpt]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/station_agent_1:/keys/enclaves/station_agent_1:ro
      - results:/var/lib/couav
  station_2:
    <<: *station
    command: [station_agent, --station, "2", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_2.ckpt]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/station_agent_2:/keys/enclaves/station_agent_2:ro
      - results:/var/lib/couav
  station_3:
    <<: *station
    command: [station_agent, --station, "3", --method, "${COUAV_METHOD:-couav-pro}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_3.ckpt]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/station_agent_3:/keys/enclaves/station_agent_3:ro
      - results:/var/lib/couav

  station_central:
    <<: *station
    profiles: [central]
    command: [station_agent, --central, --method, "${COUAV_METHOD:-sac}",
              --grpc, "0.0.0.0:50051", --config, /etc/couav/config.yaml,
              --set, "seed=${COUAV_SEED:-1}", --checkpoint, /var/lib/couav/station_central.ckpt]
    volumes:
      - ${COUAV_CONFIG:-./config/default.yaml}:/etc/couav/config.yaml:ro
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/station_agent_central:/keys/enclaves/station_agent_central:ro
      - results:/var/lib/couav

  # One experiment through the control APIs, then the collector's count and a CSV export on
  # the results volume (/var/lib/couav/<run id>.csv, next to metrics.sqlite). The fleet
  # simulator waits for the station agents itself (--startup-timeout-ms), so the runner does
  # not depend on the profile's stations.
  runner:
    <<: *couav
    depends_on:
      fleet_sim: {condition: service_healthy}
      satellite_link: {condition: service_healthy}
      metrics_collector: {condition: service_healthy}
    environment:
      <<: *couav-env
      COUAV_METHOD: ${COUAV_METHOD:-couav-pro}
      COUAV_EPISODES: ${COUAV_EPISODES:-2}
      COUAV_EVAL_EPISODES: ${COUAV_EVAL_EPISODES:-1}
      COUAV_SEED: ${COUAV_SEED:-1}
      COUAV_RUN_ID: ${COUAV_RUN_ID:-}
    volumes:
      - ${COUAV_KEYSTORE:-./keystore}/enclaves/ctl:/keys/enclaves/ctl:ro
      - results:/var/lib/couav
    healthcheck: {disable: true}
    restart: "no"
    entrypoint: [/bin/sh, -ec]
    command:
      - |
        run="$${COUAV_RUN_ID:-$$COUAV_METHOD-$$COUAV_SEED}"
        fleet="couavctl --target fleet_sim:50051"
        metrics="couavctl --target metrics_collector:50051"
        echo "runner: $$COUAV_METHOD, $$COUAV_EPISODES training + $$COUAV_EVAL_EPISODES evaluation episodes, seed $$COUAV_SEED, run $$run"
        $$fleet start --method "$$COUAV_METHOD" --episodes "$$COUAV_EPISODES" \
          --eval-episodes "$$COUAV_EVAL_EPISODES" --seed "$$COUAV_SEED" --run-id "$$run"
        start=$$(date +%s.%N)
        $$fleet wait --quiet
        echo "runner: run $$run done in $$(awk -v a=$$start -v b=$$(date +%s.%N) 'BEGIN{printf "%.1f", b-a}') s"
        # Metrics travel over DDS: wait until the collector holds every episode's sample.
        expected=$$((COUAV_EPISODES + COUAV_EVAL_EPISODES))
        for i in $$(seq 1 150); do
          n=$$($$metrics count --run-id "$$run" | sed -n 's/^episode_samples: //p')
          [ "$${n:-0}" -ge "$$expected" ] && break
          sleep 0.2
        done
        $$metrics count --run-id "$$run"
        $$metrics export "$$run.csv" --run-id "$$run"
        [ "$${n:-0}" -ge "$$expected" ]

  # Runs as Debian's `prometheus` user (deploy/prometheus/Dockerfile); its TSDB on a volume.
  prometheus:
    <<: *hardening
    image: ${COUAV_PROMETHEUS_IMAGE:-couav-prometheus:latest}
    build:
      context: deploy/prometheus
    profiles: [monitoring]
    mem_limit: ${COUAV_PROMETHEUS_MEM_LIMIT:-512m}
    memswap_limit: ${COUAV_PROMETHEUS_MEM_LIMIT:-512m}
    volumes:
      - ./deploy/prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - prometheus:/var/lib/prometheus
    ports:
      - "${COUAV_PUBLISH:-127.0.0.1}:${COUAV_PROMETHEUS_PORT-9090}:9090"
    depends_on:
      metrics_collector: {condition: service_healthy}
    networks: [couav]

networks:
  couav: {}

volumes:
  results: {}
  prometheus: {}
