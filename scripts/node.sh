#!/usr/bin/env bash
# node.sh list | info NODE: the graph's nodes; one node's subscribers, publishers and services
# (`ros2 node` where the ros2 CLI exists, else adaptive_control_ros.watching.node_tool).
# Ctrl-C ends either quietly with exit code 0.
set -euo pipefail
usage="usage: $0 list [--wait S] | info NODE [--wait S]"
case "${1:-}" in
  -h|--help) echo "$usage"; exit 0 ;;
  list|info) ;;
  *) echo "$usage" >&2; exit 2 ;;
esac
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
source "$here/env.sh"
if command -v ros2 >/dev/null 2>&1; then
  exec ros2 node "$@"
fi
exec python -m adaptive_control_ros.watching.node_tool "$@"
