#!/usr/bin/env bash
# report_xy_observer: rigid XY-table at 5 ms with the report's experiment gains (config/xy_experiment_*.yaml) with encoder positions only (report's noise, quantisation), the Kalman observer in the loop (report section 5 and appendix F), direct, indirect, composite, 4 s.
# usage: report_xy_observer.sh [--out DIR] [--no-isolation]   (default DIR: results/report_xy_observer)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_xy_observer "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/xy_table_encoder.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/xy_circle.yaml")
OBSERVER=(--params-file "$CONFIG_CTRL/xy_observer.yaml")
for law in direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/xy_experiment_$law.yaml" -r /joint_states:=/observer/joint_states)
  run_case "$law" 4.0
done
analyze_cases "direct indirect composite" --true-parameters 3.7e-3 3.88e-4 0.447 0.154 \
  --windows 0:1 1: --position-threshold 0.01 0.01
