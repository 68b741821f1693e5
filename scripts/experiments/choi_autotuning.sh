#!/usr/bin/env bash
# choi_autotuning: 3-DOF arm on Choi's six-line path (hexagon of six 0.5 s segments), auto-tuning inverse-optimal PID with and without tuning (Choi et al. 2003), 9 s.
# usage: choi_autotuning.sh [--out DIR] [--no-isolation]   (default DIR: results/choi_autotuning)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init choi_autotuning "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/arm3_choi.yaml" -p "effort_limit:=[500.0, 500.0, 500.0]")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/arm_lines.yaml")
LIMIT=(-p "effort_limit:=[500.0, 500.0, 500.0]")   # the controller's anti-windup knows the plant's limit
CONTROLLER=(--params-file "$CONFIG_CTRL/arm3_autotuning_pid.yaml" "${LIMIT[@]}")
run_case tuning 9.0
CONTROLLER=(--params-file "$CONFIG_CTRL/arm3_autotuning_pid.yaml" "${LIMIT[@]}" -p "tuning_rate:=[0.0, 0.0, 0.0]")
run_case no_tuning 9.0
analyze_cases "tuning no_tuning" --windows 0:3 3: --position-threshold 0.02
