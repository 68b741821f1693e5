#!/usr/bin/env bash
# ros2run.sh PKG EXE [ARGS...]: start a node as `ros2 run PKG EXE ARGS...` does.
# With a ros2 CLI (a sourced Jazzy install and a colcon-built workspace) this is `ros2 run`;
# without one it runs the installed executable <install>/PKG/lib/PKG/EXE with the same
# arguments (--ros-args -p name:=value, --params-file FILE, -r from:=to).
set -euo pipefail
if [ $# -lt 2 ]; then echo "usage: $0 PKG EXE [ARGS...]" >&2; exit 2; fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
source "$here/env.sh"
pkg="$1"; exe="$2"; shift 2
if command -v ros2 >/dev/null 2>&1; then
  exec ros2 run "$pkg" "$exe" "$@"
fi
bin="$ADAPTIVE_CONTROL_ROOT/install/$pkg/lib/$pkg/$exe"
if [ ! -x "$bin" ]; then
  echo "ros2run.sh: no executable $exe in package $pkg (looked for $bin); run scripts/setup.sh" >&2
  exit 1
fi
exec "$bin" "$@"
