#!/usr/bin/env bash
# all.sh [--out DIR] [--no-isolation] [--composed]: every experiment (the seeds' and issue 25's), one after the other, into
# DIR/<experiment>/ (default results/), then the results page docs/results.md generated from
# their summaries and bags by claims.py.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="$root/results"; pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --no-isolation|--composed) pass+=("$1"); shift ;;
    *) echo "usage: $0 [--out DIR] [--no-isolation] [--composed]" >&2; exit 2 ;;
  esac
done
experiments=(report_tr_equivalent report_tr_damping report_tr_time_varying report_tr_gamma_sweep
             ctc_baseline report_xy_table report_xy_flexible report_xy_observer choi_autotuning
             nicosia_robust nicosia_self_tuning retune_live ur5_payload panda_wrong_inertials)
for e in "${experiments[@]}"; do
  if [ -e "$out/$e/summary.json" ]; then echo "all: $e done already ($out/$e)"; continue; fi
  rm -rf "${out:?}/$e"
  bash "$here/$e.sh" --out "$out/$e" "${pass[@]+"${pass[@]}"}"
done
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
python "$here/claims.py" --results "$out" --markdown "$root/docs/results.md"
