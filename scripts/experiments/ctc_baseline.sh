#!/usr/bin/env bash
# ctc_baseline: TR-robot, computed torque with the true, half and double parameters (report appendix H), 6 s.
# usage: ctc_baseline.sh [--out DIR] [--no-isolation]   (default DIR: results/ctc_baseline)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init ctc_baseline "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/tr_robot.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
CONTROLLER=(--params-file "$CONFIG_CTRL/tr_computed_torque.yaml")
run_case true_parameters 6.0
CONTROLLER=(--params-file "$CONFIG_CTRL/tr_computed_torque.yaml" -p "a0:=[2.5, 1.25, 1.1666666666666667]")
run_case half_parameters 6.0
CONTROLLER=(--params-file "$CONFIG_CTRL/tr_computed_torque.yaml" -p "a0:=[10.0, 5.0, 4.666666666666667]")
run_case double_parameters 6.0
analyze_cases "true_parameters half_parameters double_parameters" --windows 0:1 1:
