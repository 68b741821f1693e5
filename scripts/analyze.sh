#!/usr/bin/env bash
# analyze.sh BAG OUT_DIR [MORE_BAGS...] [analyze options]: figures (PNG) and OUT_DIR/summary.json
# of the run(s) recorded in the bag(s), read from the bags only. Options as `analyze --help`:
# --labels, --true-parameters, --windows START:END, --joints, --position-threshold,
# --estimate-tolerance.
set -euo pipefail
if [ $# -lt 2 ]; then echo "usage: $0 BAG OUT_DIR [MORE_BAGS...] [analyze options]" >&2; exit 2; fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bag="$1"; out="$2"; shift 2
exec "$here/ros2run.sh" adaptive_control_ros analyze "$bag" --out "$out" "$@"
