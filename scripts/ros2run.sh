#!/usr/bin/env bash
# ros2run.sh PKG EXE [ARGS...]: start a node as `ros2 run PKG EXE ARGS...` does.
# With a ros2 CLI (a sourced Jazzy install and a colcon-built workspace) this is `ros2 run`;
# without one it runs the installed executable <install>/PKG/lib/PKG/EXE with the same
# arguments (--ros-args -p name:=value, --params-file FILE, -r from:=to). A package or an
# executable that is not installed is named with the ones that are (exit 1); a --params-file
# that does not exist is one line naming it (exit 2).
set -euo pipefail
if [ $# -lt 2 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  usage="usage: $0 PKG EXE [ARGS...]  (EXE --help: what it does)"
  if [ $# -ge 1 ] && [[ "$1" == -* ]]; then echo "$usage"; exit 0; fi
  echo "$usage" >&2; exit 2
fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
source "$here/env.sh"
pkg="$1"; exe="$2"; shift 2
previous=
for arg in "$@"; do
  if [ "$previous" = "--params-file" ] && [ ! -f "$arg" ]; then
    echo "ros2run.sh: no params file $arg" >&2
    exit 2
  fi
  previous="$arg"
done
if command -v ros2 >/dev/null 2>&1; then
  exec ros2 run "$pkg" "$exe" "$@"
fi
lib="$ADAPTIVE_CONTROL_ROOT/install/$pkg/lib/$pkg"
if [ ! -d "$lib" ]; then
  packages=
  for dir in "$ADAPTIVE_CONTROL_ROOT"/install/*/; do
    name="$(basename "$dir")"
    if [ -d "$dir/lib/$name" ]; then packages="$packages $name"; fi
  done
  echo "ros2run.sh: no package $pkg (packages with executables:${packages:- none: run scripts/setup.sh})" >&2
  exit 1
fi
bin="$lib/$exe"
if [ ! -x "$bin" ] || [ -d "$bin" ]; then
  executables="$(find "$lib" -maxdepth 1 -type f -perm -u+x -printf '%f\n' | sort | paste -sd ' ')"
  echo "ros2run.sh: no executable $exe in package $pkg (executables: $executables)" >&2
  exit 1
fi
exec "$bin" "$@"
