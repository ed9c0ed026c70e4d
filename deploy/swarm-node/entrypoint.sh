#!/bin/sh
# The simulated node's start: the engine here cannot give a container --privileged (its
# bounding set lacks CAP_SYS_RESOURCE, which --privileged asks for), so the node runs with
# every other capability and nothing confined (tests/e2e/swarm_nodes.sh's node_run), and the
# mounts --privileged would have made writable are made so here: /sys, and the cgroup v1
# hierarchies, which the outer engine mounts read-only and are mounted afresh (the node's own
# cgroup namespace). Then dockerd, with the arguments given.
set -e
mount -o remount,rw /sys
if [ -e /sys/fs/cgroup/cgroup.controllers ]; then
  echo "couav-swarm-node: this entry point mounts cgroup v1 hierarchies; this host has cgroup v2" >&2
  exit 1
fi
for d in /sys/fs/cgroup/*/; do
  if mountpoint -q "$d"; then umount "$d" 2>/dev/null || umount -l "$d" || true; fi
done
mount -o remount,rw /sys/fs/cgroup
for c in blkio cpu cpuacct cpuset devices freezer memory pids; do
  mkdir -p "/sys/fs/cgroup/$c"
  mount -t cgroup -o "$c" cgroup "/sys/fs/cgroup/$c" || echo "couav-swarm-node: no cgroup $c" >&2
done
mkdir -p /sys/fs/cgroup/systemd
mount -t cgroup -o none,name=systemd cgroup /sys/fs/cgroup/systemd
exec dockerd "$@"
