#!/usr/bin/env bash
# test.sh [--quick] [PYTEST ARGS...]: set up, then run the whole suite (unit tests and ROS graph
# tests) inside fresh loopback-only network and PID namespaces (scripts/ns.sh). Exits non-zero
# when a test fails or when no test ran. --quick: only the tests that start no process (neither
# marked `ros` nor `processes`), for the inner loop; the full suite is the CI command.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
quick=()
if [ "${1:-}" = "--quick" ]; then shift; quick=(-m "not ros and not processes"); fi
# test files in parallel, one per core (pytest-xdist; a file's tests stay on one worker, each
# module on ROS_DOMAIN_IDs of its worker's own: conftest.py); TEST_WORKERS=1 for one at a time
parallel=(-n "${TEST_WORKERS:-$(nproc)}" --dist loadfile)
set +e
# scripts/ns.sh: unshare -rnmpf --mount-proc --kill-child with only loopback up, a private
# /dev/shm, LOCALHOST discovery and this ROS_DOMAIN_ID: no packet leaves the machine, no
# process outlives the run
scripts/ns.sh python -m pytest "${parallel[@]}" "${quick[@]+"${quick[@]}"}" "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then echo "test.sh: no test ran" >&2; exit 1; fi
exit "$rc"
