#!/usr/bin/env bash
# demo.sh [--no-isolation] [--composed]: the main job. Sets up on first use, runs the TR-robot comparison of
# direct, indirect and composite adaptive control through ROS (five nodes per run, lockstep, the
# report's data; scripts/experiments/report_tr_equivalent.sh), prints the seed's claims next to
# the numbers measured here, and leaves bags, figures, summary.json and a video of the composite
# run (composite.mp4, scripts/render.sh) under results/report_tr_equivalent/. --composed: the
# loop nodes of each run in one container process (scripts/experiments/lib.sh), same bags.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
out="results/report_tr_equivalent"
if [ -e "$out" ]; then
  stamp="$(date +%Y%m%d-%H%M%S)"
  echo "demo: moving the previous $out to $out.$stamp"
  mv "$out" "$out.$stamp"
fi
bash scripts/experiments/report_tr_equivalent.sh --out "$out" "$@"
# shellcheck disable=SC1091
source scripts/env.sh
python scripts/experiments/claims.py --results results --experiments report_tr_equivalent
# a video of the composite run: the TR-robot at the bag's states, reference and achieved paths
scripts/render.sh "$out/composite/bag" "$out/composite.mp4"
echo "demo: bags, figures (*.png), summary.json and composite.mp4 in $out/"
