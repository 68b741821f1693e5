#!/usr/bin/env bash
# report_tr_damping: TR-robot with unmodelled viscous damping b = 100 on phi (report section 3.5): direct, indirect, composite, 6 s.
# usage: report_tr_damping.sh [--out DIR] [--no-isolation]   (default DIR: results/report_tr_damping)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_tr_damping "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/tr_robot_damping.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
for law in direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/tr_$law.yaml")
  run_case "$law" 6.0
done
analyze_cases "direct indirect composite" --true-parameters 5 2.5 2.3333333333333335 \
  --windows 0:2 2: --position-threshold 1e-4 1e-3
