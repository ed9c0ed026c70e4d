# Override of compose.yaml for several hosts: the services join an attachable overlay network
# that spans the hosts (Docker swarm), instead of a per-host bridge. Multicast does not cross
# overlay networks, so use it together with deploy/compose.discovery.yaml (Discovery Server):
#
#   # once, on the manager:  docker swarm init
#   #                        docker network create -d overlay --attachable couav-overlay
#   # on every other host:   docker swarm join ...   (the command `swarm init` printed)
#   f="-f compose.yaml -f deploy/compose.discovery.yaml -f deploy/compose.overlay.yaml"
#   host A: deploy/compose.sh $f up -d discovery fleet_sim satellite_link metrics_collector
#   host B: deploy/compose.sh $f up -d station_0 station_1
#   host C: deploy/compose.sh $f up -d station_2 station_3
#   host A: deploy/compose.sh $f run --rm runner
#
# Every host needs the same image (deploy/build-image.sh there, or docker save | docker load),
# the same configuration file and the same COUAV_* environment (method, seed, domain).
# Service names resolve across the overlay, so `discovery:11811` and `fleet_sim:50051` work
# from every host. Not tested on several hosts here (docs/DEPLOYMENT.md).
networks:
  couav:
    external: true
    name: ${COUAV_OVERLAY_NETWORK:-couav-overlay}
