#!/usr/bin/env bash
# report_tr_equivalent: TR-robot, direct vs indirect vs composite adaptive control (report sections 3.4-3.5): payload circle r = 0.3 m, w = 1 rad/s, 6 s.
# usage: report_tr_equivalent.sh [--out DIR] [--no-isolation]   (default DIR: results/report_tr_equivalent)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_tr_equivalent "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/tr_robot.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
for law in direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/tr_$law.yaml")
  run_case "$law" 6.0
done
analyze_cases "direct indirect composite" --true-parameters 5 2.5 2.3333333333333335 \
  --windows 0:1.5 1.5: --position-threshold 1e-4 1e-3
