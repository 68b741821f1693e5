#!/usr/bin/env bash
# retune_live: TR-robot under computed torque with half the true parameters; while it runs, scripts/param.sh raises KD from 100 to 400 (the change is in the bag's /parameter_events and the efforts after it differ), 8 s.
# usage: retune_live.sh [--out DIR] [--no-isolation]   (default DIR: results/retune_live)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init retune_live "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/tr_robot.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
CONTROLLER=(--params-file "$CONFIG_CTRL/tr_computed_torque.yaml" -p "a0:=[2.5, 1.25, 1.1666666666666667]")
# set at sim time 3 s exactly (the plant pauses there until the value is set)
SET_AT=(3.0 /controller kd "[400.0, 400.0]")
run_case retune 8.0
analyze_cases "retune" --windows 0:1 1:
