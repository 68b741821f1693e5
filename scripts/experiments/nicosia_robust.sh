#!/usr/bin/env bash
# nicosia_robust: 3-DOF arm on a Cartesian straight line with a trapezoidal velocity law (peak 1.5 m/s), robust tracking of Nicosia & Tomei Theorem 1 with k0 = 10, k = 1000, k1 = 0, 100, 1000; run at T = 50 us, where those gains are inside the sampled-data limit (at 1 ms the node refuses k1 > 60), 1.5 s.
# usage: nicosia_robust.sh [--out DIR] [--no-isolation]   (default DIR: results/nicosia_robust)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init nicosia_robust "$@"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/arm3_line.yaml" -p control_period:=5.0e-5 -p physics_dt:=5.0e-5)
TRAJECTORY=(--params-file "$CONFIG_TRAJ/arm_trapezoid_line.yaml")
for k1 in 0.0 100.0 1000.0; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/arm3_robust.yaml" -p control_period:=5.0e-5 -p "k1:=$k1")
  run_case "k1_${k1%.0}" 1.5
done
analyze_cases "k1_0 k1_100 k1_1000" --windows 0:0.3 0.3: --position-threshold 1e-3
