#!/usr/bin/env bash
# render.sh BAG OUT.(mp4|gif) [--fps 30] [--size WxH] [--model NAME] [--no-paths]: a video of
# the recorded run, rendered offscreen by MuJoCo (MUJOCO_GL=egl unless set): the robot at the
# bag's joint states in sim time, the reference path (green) and the achieved path (blue).
# See docs/watching.md.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
case "${1:-}" in -h|--help) exec "$here/ros2run.sh" adaptive_control_ros render --help ;; esac
if [ $# -lt 2 ]; then echo "usage: $0 BAG OUT.(mp4|gif) [--fps 30] [--size WxH] [--model NAME] [--no-paths]" >&2; exit 2; fi
export MUJOCO_GL="${MUJOCO_GL:-egl}"
exec "$here/ros2run.sh" adaptive_control_ros render "$@"
