#!/usr/bin/env bash
# Simulated swarm nodes for tests/e2e/swarm_test.sh (COUAV_E2E_SWARM_NODES=N): N Docker engines
# in containers (deploy/swarm-node), on a bridge network of their own, joined to this engine's
# swarm as workers, each with the couav image loaded (no registry). Simulated nodes on one
# machine, not hosts: what they test is placement, the overlay between engines, secrets and
# configs handed to other nodes, and a node lost (docs/DEPLOYMENT.md, "Several nodes on one
# machine").
#
# Sourced after tests/e2e/stack.sh; uses docker, project, work, root, services, COUAV_IMAGE,
# COUAV_STACK.
# shellcheck disable=SC2154  # those are set by the sourcing scripts
# nodes_up N makes this engine a swarm manager advertising on the nodes' bridge (the address
# its VXLAN packets to the nodes leave from: with another advertise address the nodes drop them
# as coming from an unknown tunnel end) and labels the nodes couav.zone=zone-0 (this one, also
# couav.results=true) .. zone-N; nodes_down removes them, their engines' volumes and network.
nodes_network="${project}-nodes"
node_names=()

node_run() {  # name: a node's container, every capability but the one the engine lacks
  docker run -d --name "$1" --hostname "$1" --network "$nodes_network" \
    --cap-add ALL --cap-drop SYS_RESOURCE --security-opt seccomp=unconfined \
    --security-opt apparmor=unconfined --security-opt systempaths=unconfined \
    --device-cgroup-rule 'a *:* rwm' --cgroupns private --tmpfs /run \
    -v "$1-docker:/var/lib/docker" couav-swarm-node:latest >/dev/null
}

node_engine_ready() {  # name: waits up to 60 s for the node's engine
  local _
  for _ in $(seq 1 60); do
    docker exec "$1" docker info >/dev/null 2>&1 && return 0
    sleep 1
  done
  echo "e2e: the engine of node $1 did not start:"; docker logs --tail 20 "$1"; return 1
}

nodes_up() {
  local count="$1" gateway token name i
  docker build -q -t couav-swarm-node:latest "${root}/deploy/swarm-node" >/dev/null
  docker network create "$nodes_network" >/dev/null
  gateway="$(docker network inspect -f '{{(index .IPAM.Config 0).Gateway}}' "$nodes_network")"
  docker swarm init --advertise-addr "$gateway" >/dev/null
  docker node update --label-add couav.results=true --label-add couav.zone=zone-0 \
    "$(docker info --format '{{.Swarm.NodeID}}')" >/dev/null
  token="$(docker swarm join-token -q worker)"
  for i in $(seq 1 "$count"); do
    name="${project}-node${i}"
    node_names+=("$name")
    node_run "$name"
  done
  i=0
  for name in "${node_names[@]}"; do
    i=$((i + 1))
    node_engine_ready "$name"
    docker save "$COUAV_IMAGE" | docker exec -i "$name" docker load -q >/dev/null
    docker exec "$name" docker swarm join --token "$token" "${gateway}:2377" >/dev/null
    docker node update --label-add "couav.zone=zone-${i}" "$name" >/dev/null
  done
  # Every node Ready before the stack is placed (a joining node is not a candidate yet).
  local _
  for _ in $(seq 1 60); do
    [ "$(docker node ls --format '{{.Status}}' | grep -c '^Ready$')" -gt "$count" ] && return 0
    sleep 1
  done
  echo "e2e: not every node is Ready:"; docker node ls; return 1
}

# The nodes' containers of the stack's services: "service node" lines, one per running task.
task_nodes() {
  local s
  for s in "${services[@]}"; do
    docker service ps "${COUAV_STACK}_${s}" --filter desired-state=running \
      --format "${s} {{.Node}}" 2>/dev/null | sed -n 1p  # reads all: no SIGPIPE under pipefail
  done
}

nodes_down() {
  local name
  for name in "${node_names[@]}"; do
    docker exec "$name" docker swarm leave --force >/dev/null 2>&1
    docker rm -f "$name" >/dev/null 2>&1
    docker volume rm "${name}-docker" >/dev/null 2>&1
    docker node rm --force "$name" >/dev/null 2>&1
  done
  docker network rm "$nodes_network" >/dev/null 2>&1
}
