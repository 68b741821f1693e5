#!/usr/bin/env bash
# bag.sh info BAG | play BAG [--rate R] [--topics T...] [--wait-for-subscribers N]: what a bag
# holds (ros2 bag info), and a recorded run published again at its recorded times with its own
# stamps (ros2 bag play), so that live_view and topic.sh watch it as a live run
# (adaptive_control_ros.recording.bag_tool). Ctrl-C ends either quietly with exit code 0.
set -euo pipefail
usage="usage: $0 info BAG | play BAG [--rate R] [--topics T...] [--wait-for-subscribers N]"
case "${1:-}" in
  -h|--help) echo "$usage"; exit 0 ;;
  info|play) ;;
  *) echo "$usage" >&2; exit 2 ;;
esac
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
source "$here/env.sh"
exec python -m adaptive_control_ros.recording.bag_tool "$@"
