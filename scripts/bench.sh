#!/usr/bin/env bash
# bench.sh [--quick] [--composed] [--before FILE] [--source DIR] [--out DIR] [--no-doc]: set up, then run
# every benchmark of scripts/benchmarks (run_all.py) inside the loopback-only namespace of
# scripts/ns.sh; prints each figure, writes DIR/results.json (default results/bench) and
# docs/performance.md. --source DIR benchmarks another source tree (e.g. a `git archive` of an
# older commit) for a before/after comparison; --before FILE puts that run's figures next to
# this one's in the doc. The graph rows run both ways, one process per node and composed (the
# loop nodes in one container process); --composed also runs the lockstep repeat and variants
# composed. --soak [MINUTES] runs only the soak row instead (realtime composed at 1 kHz on the UR5
# composite case, intra-process, default 30 minutes: DIR/soak_WAIT.json, and the doc when
# DIR/results.json exists); --soak-wait timer|spin: the soak plant's realtime_wait (default
# timer, the plant's default); --soak-through-middleware: the container without intra-process
# delivery (DIR/soak_WAIT_dds.json).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh >/dev/null
# shellcheck disable=SC1091
source scripts/env.sh
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-43}"
# the machine is recorded by its CPU model, core count, load and stolen time only (run_all.py):
# nothing of the host's processes, paths or names goes into the results or the doc
echo "bench.sh: load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2
scripts/ns.sh python scripts/benchmarks/run_all.py "$@"
