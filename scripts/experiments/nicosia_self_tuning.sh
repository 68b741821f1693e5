#!/usr/bin/env bash
# nicosia_self_tuning: 3-DOF arm, self-tuning set-point regulator of Nicosia & Tomei Theorem 2 from q = 0 to q_d = pi/10 each under gravity, at T = 0.5 ms; estimate rate 200 (the theorem's rate 1 needs about 2,000 s) and, for comparison, theta^ frozen at its initial value, 12 s.
# usage: nicosia_self_tuning.sh [--out DIR] [--no-isolation]   (default DIR: results/nicosia_self_tuning)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init nicosia_self_tuning "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/arm3.yaml" -p control_period:=5.0e-4 -p physics_dt:=5.0e-4)
TRAJECTORY=(--params-file "$CONFIG_TRAJ/arm_setpoint.yaml")
CONTROLLER=(--params-file "$CONFIG_CTRL/arm3_self_tuning.yaml" -p control_period:=5.0e-4
            -p "estimate_rate:=[0.0, 200.0, 200.0]")
run_case adaptive 12.0
CONTROLLER=(--params-file "$CONFIG_CTRL/arm3_self_tuning.yaml" -p control_period:=5.0e-4
            -p "estimate_rate:=[0.0, 0.0, 0.0]")
run_case frozen 12.0
analyze_cases "adaptive frozen" --windows 0:6 6: --position-threshold 1e-4
