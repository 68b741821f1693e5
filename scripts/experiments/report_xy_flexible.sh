#!/usr/bin/env bash
# report_xy_flexible: flexible XY-table (x wheels joined by a torsion spring k = 10 N m/rad, unmodelled: the controller uses the rigid model), direct, indirect, composite, 4 s.
# usage: report_xy_flexible.sh [--out DIR] [--no-isolation]   (default DIR: results/report_xy_flexible)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_xy_flexible "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/xy_table_flexible.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/xy_circle.yaml")
for law in direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/xy_$law.yaml")
  run_case "$law" 4.0
done
analyze_cases "direct indirect composite" --joints phi1 phi3 --windows 0:1 1: \
  --position-threshold 0.01 0.01
