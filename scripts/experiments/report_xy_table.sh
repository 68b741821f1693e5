#!/usr/bin/env bash
# report_xy_table: rigid XY-table from a^(0) = 0, direct, indirect, composite (report section 4.3), situation 1 (w0 = 10 rad/s, beta = 1: KD = 2 beta w0 a, Lambda = w0 / (2 beta)) and situation 2 (w0 = 50, beta = 5), 4 s.
# usage: report_xy_table.sh [--out DIR] [--no-isolation]   (default DIR: results/report_xy_table)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_xy_table "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/xy_table.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/xy_circle.yaml")
cases=()
for law in direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/xy_$law.yaml")
  run_case "situation1_$law" 4.0
  # situation 2: KD = 2 * 5 * 50 * [a1, a2] = 500 [3.7e-3, 3.88e-4], Lambda = 50 / 10
  CONTROLLER=(--params-file "$CONFIG_CTRL/xy_$law.yaml" -p "kd:=[1.85, 0.194]" -p "lam:=[5.0, 5.0]")
  run_case "situation2_$law" 4.0
  cases+=("situation1_$law" "situation2_$law")
done
analyze_cases "${cases[*]}" --true-parameters 3.7e-3 3.88e-4 0.447 0.154 --windows 0:1 1: \
  --position-threshold 0.01 0.01
