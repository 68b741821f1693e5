#!/usr/bin/env bash
# setup.sh: make the project ready on this machine; idempotent, seconds on a ready machine.
# - .venv/ at the repository root with the pinned versions of requirements.lock
#   (ROS 2 Jazzy rclpy and common_interfaces wheels, numpy, scipy, pin, mujoco, rosbags, ...);
# - the four ament_python packages built by colcon (--symlink-install) into install/, so each
#   executable sits where `ros2 run` looks: install/<pkg>/lib/<pkg>/<exe>.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

# Rebuild when what colcon installs changes (package manifests, entry points, data files);
# code is symlinked, so editing a module needs no rebuild. The listings leave out __pycache__:
# the kernels' numba cache appears there once they are compiled, and a listing with it changed
# the hash of a fresh clone's second run (14 s of colcon build again).
build_hash() {
  (cat requirements.lock; for p in msgs_schema plant_sim_ros trajectory_ros adaptive_control_ros; do
    cat "$p/package.xml" "$p/setup.py" "$p/setup.cfg"
    ls -I __pycache__ "$p/config" "$p/$p" "$p/$p/models" 2>/dev/null || true
  done) | sha256sum | cut -d' ' -f1
}
kernels_hash() {
  (cat requirements.lock; grep -rl --include='*.py' '@njit' msgs_schema plant_sim_ros \
    trajectory_ros adaptive_control_ros | sort | xargs cat) | sha256sum | cut -d' ' -f1
}
if [ "${1:-}" = "--hashes" ]; then  # what decides a rebuild, for the test: nothing is changed
  echo "build $(build_hash)"; echo "kernels $(kernels_hash)"; exit 0
fi
python="${PYTHON:-python3.11}"
command -v "$python" >/dev/null 2>&1 || python=python3

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($python --version)"
  "$python" -m venv .venv
fi
lock_hash="$(sha256sum requirements.lock | cut -d' ' -f1)"
if [ "$(cat .venv/.lock-hash 2>/dev/null)" != "$lock_hash" ]; then
  echo "setup: installing requirements.lock"
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
  echo "$lock_hash" > .venv/.lock-hash
fi

# Xvfb (Debian's xvfb), a virtual display for the viewer test: installed when missing, as root
# with apt-get; elsewhere that test is skipped with the reason.
if ! command -v Xvfb >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing xvfb (apt-get)"
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb; } >/dev/null 2>&1 \
    || echo "setup: apt-get could not install xvfb: the viewer test will be skipped" >&2
fi

build_hash="$(build_hash)"
if [ "$(cat install/.build-hash 2>/dev/null)" != "$build_hash" ]; then
  echo "setup: colcon build"
  .venv/bin/colcon --log-base build/log build --symlink-install --base-paths . \
    --build-base build --install-base install --event-handlers console_cohesion- summary+ \
    > .venv/colcon.log 2>&1 || { cat .venv/colcon.log; exit 1; }
  echo "$build_hash" > install/.build-hash
fi
# the compiled kernels (numba, cache=True) into numba's on-disk cache next to their sources, once
# per change of those sources, so that no node, worker or test compiles on its first step
kernels_hash="$(kernels_hash)"
if [ "$(cat install/.kernels-hash 2>/dev/null)" != "$kernels_hash" ]; then
  echo "setup: compiling the kernels (numba cache)"
  # numba checks a cached kernel against its own file only, not against the kernels it calls
  # in other files: a kernel calling a changed one would load its stale code, so all go
  find msgs_schema plant_sim_ros trajectory_ros adaptive_control_ros -path '*/__pycache__/*' \
    \( -name '*.nbi' -o -name '*.nbc' \) -delete
  # shellcheck disable=SC1091
  (source scripts/env.sh && python -m adaptive_control_ros.precompile)
  echo "$kernels_hash" > install/.kernels-hash
fi
# tests/js: Foxglove's npm protocol client (@foxglove/ws-protocol, foxglove.websocket.v1) for the
# live_view test, from tests/js/package-lock.json; only where npm exists (the test skips otherwise)
js_hash="$(sha256sum tests/js/package-lock.json | cut -d' ' -f1)"
if command -v npm >/dev/null 2>&1 && [ "$(cat tests/js/node_modules/.lock-hash 2>/dev/null)" != "$js_hash" ]; then
  echo "setup: npm ci in tests/js"
  if (cd tests/js && npm ci --no-audit --no-fund --silent); then
    echo "$js_hash" > tests/js/node_modules/.lock-hash
  else
    echo "setup: npm ci in tests/js failed: the foxglove.websocket.v1 viewer test will skip" >&2
  fi
fi
echo "setup: ready (source scripts/env.sh for a shell with the project's environment)"
