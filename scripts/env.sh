# Source me: the project's environment (venv, colcon install space, safe ROS defaults).
# Where a real ROS 2 Jazzy is sourced before this, its ros2 CLI stays on PATH.
_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ADAPTIVE_CONTROL_ROOT="$_root"
# shellcheck disable=SC1091
source "$_root/.venv/bin/activate"
if [ -f "$_root/install/local_setup.bash" ]; then
  # colcon's local setup: AMENT_PREFIX_PATH, PYTHONPATH and PATH of the four packages.
  # It reads unset variables, so `set -u` of a calling script is lifted around it.
  case $- in *u*) _nounset=1; set +u ;; *) _nounset= ;; esac
  # shellcheck disable=SC1091
  source "$_root/install/local_setup.bash"
  [ -n "$_nounset" ] && set -u
  unset _nounset
fi
# Discovery stays on this host unless the user says otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# Fast DDS announces each participant every 0.5 s instead of 3 s, so a node started beside a
# running graph is matched within 0.5 s (the file says what was measured); a user's own profile
# file wins.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_root/msgs_schema/config/fastdds_discovery.xml}"
export MPLBACKEND="${MPLBACKEND:-Agg}"
unset _root
