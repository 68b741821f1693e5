#!/usr/bin/env bash
# topic.sh list | info TOPIC | echo TOPIC [--field NAME] [--once] | hz TOPIC [--window N] [--count N]:
# the graph's topics with their types; one topic's type, publishers and subscribers; one topic's
# messages with the project's labelled Float64MultiArray fields by name; a topic's rate
# (adaptive_control_ros topic_tool; the ros2 topic CLI, where one exists, for its other verbs).
# Ctrl-C ends every verb quietly with exit code 0. See docs/watching.md.
set -euo pipefail
usage="usage: $0 list | info TOPIC | echo TOPIC [--field NAME] [--once] | hz TOPIC [--window N] [--count N]
  (each verb's options: $0 VERB --help)"
if [ $# -lt 1 ]; then echo "$usage" >&2; exit 2; fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
case "$1" in
  -h|--help) echo "$usage"; exec "$here/ros2run.sh" adaptive_control_ros topic_tool --help ;;
  list|info|echo|hz) exec "$here/ros2run.sh" adaptive_control_ros topic_tool "$@" ;;
  *) if command -v ros2 >/dev/null 2>&1; then exec ros2 topic "$@"; fi
     echo "$0: unknown command $1 (list, info, echo, hz; --help)" >&2; exit 2 ;;
esac
