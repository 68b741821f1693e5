#!/usr/bin/env bash
# report_tr_gamma_sweep: TR-robot, direct adaptive control with Gamma = 100, 1000, 3000 (report appendix C), 6 s.
# usage: report_tr_gamma_sweep.sh [--out DIR] [--no-isolation]   (default DIR: results/report_tr_gamma_sweep)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_tr_gamma_sweep "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/tr_robot.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
for g in 100.0 1000.0 3000.0; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/tr_direct.yaml" -p "gamma:=[$g, $g, $g]")
  run_case "gamma_${g%.0}" 6.0
done
analyze_cases "gamma_100 gamma_1000 gamma_3000" --true-parameters 5 2.5 2.3333333333333335 \
  --windows 0:2 2:
