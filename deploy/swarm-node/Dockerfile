# A simulated swarm node: a Docker engine in a container (Docker-in-Docker), for testing the
# stack on several nodes on one machine (tests/e2e/swarm_test.sh with COUAV_E2E_SWARM_NODES;
# docs/DEPLOYMENT.md, "Several nodes on one machine"). Not for production: a real swarm's nodes
# are hosts. Built from the project's Debian base (deploy/make-base-image.sh), Debian's
# docker.io inside.
#
#   docker build -t couav-swarm-node:latest deploy/swarm-node
FROM debian:bookworm-slim
RUN apt-get update -q \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
       docker.io iptables ca-certificates iproute2 procps \
    && rm -rf /var/lib/apt/lists/*
COPY entrypoint.sh /usr/local/bin/couav-swarm-node
ENTRYPOINT ["/usr/local/bin/couav-swarm-node"]
