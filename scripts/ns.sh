#!/usr/bin/env bash
# ns.sh CMD [ARGS...]: run CMD in fresh user, network, mount and PID namespaces that hold only
# loopback, with a private /dev/shm (no stale Fast DDS shared-memory files), a private
# /tmp/.X11-unix (an X server started inside, such as the viewer test's Xvfb, is reached by no
# other namespace's clients and its socket cannot be replaced by theirs) and a ROS_DOMAIN_ID
# of its own. Nothing leaves the machine and every process dies with CMD.
set -euo pipefail
if [ $# -lt 1 ]; then echo "usage: $0 CMD [ARGS...]" >&2; exit 2; fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 100) + 1 ))}"
exec unshare -rnmpf --mount-proc --kill-child bash -c '
  set -e
  ip link set lo up
  mount -t tmpfs tmpfs /dev/shm
  mkdir -p /tmp/.X11-unix && mount -t tmpfs tmpfs /tmp/.X11-unix
  exec "$@"' ns "$@"
