#!/usr/bin/env bash
# param.sh get|set|list|describe|dump NODE [NAME [VALUE]]: read or change a running node's
# parameters. `ros2 param` where the ros2 CLI exists, else the project's client of the standard
# rcl_interfaces parameter services (adaptive_control_ros param_client). VALUE is YAML: 50 is an
# integer (the nodes accept it for a double, and one number for an array "one for all"), 50.0 a
# double, [1.0, 2.0] an array, true a bool.
# param.sh dump NODE > FILE.yaml: every parameter as a params file that starts the node again
# with the same values (--ros-args --params-file FILE.yaml).
# param.sh set --at T NODE NAME VALUE: at sim time T of a lockstep run (the plant pauses at T
# until the value is set; param_client always, ros2 param has no such option).
# param_client exits 0 on success, 1 when the node refuses (its reason is printed), 2 when the node
# does not answer.
set -euo pipefail
usage="usage: $0 get|set|list|describe|dump NODE [NAME [VALUE]]  (set --at T NODE NAME VALUE)"
case "${1:-}" in
  -h|--help) echo "$usage"; sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
esac
if [ $# -lt 2 ]; then echo "$usage" >&2; exit 2; fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
source "$here/env.sh"
if command -v ros2 >/dev/null 2>&1 && [[ " $* " != *" --at "* ]]; then
  exec ros2 param "$@"
fi
exec "$here/ros2run.sh" adaptive_control_ros param_client "$@"
