#!/usr/bin/env bash
# report_tr_time_varying: TR-robot whose payload mass varies as m2(t) = 2 + sin(0.5 t) (report section 3.5): direct, indirect, composite, 15 s.
# usage: report_tr_time_varying.sh [--out DIR] [--no-isolation]   (default DIR: results/report_tr_time_varying)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init report_tr_time_varying "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/tr_robot_payload.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
for law in direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/tr_$law.yaml")
  run_case "$law" 15.0
done
# the true a1(t) = 5 + sin(0.5 t) varies: no constant true parameters to draw
analyze_cases "direct indirect composite" --windows 0:2 2:
