#!/usr/bin/env bash
# ur5_payload: the UR5 on its Fourier excitation path picks up an unknown 2 kg payload at t = 5 s
# (issue 25): computed torque with the URDF's parameters (frozen), direct, indirect and
# composite, every law starting from the URDF's own base parameters (a0_model_scale 1: the
# model is right until the pick-up, the payload is the only unknown), 10 s.
# usage: ur5_payload.sh [--out DIR] [--no-isolation] [--composed]   (default DIR: results/ur5_payload)
# UR5_PAYLOAD_DURATION and UR5_PAYLOAD_AT (sim s) shorten the run for a test (default 10.0, 5.0).
#
# The payload: 2 kg, centre of mass 5 cm out along tool0's z (the flange's axis), the inertia of
# a 2 kg cube of 10 cm about its centre (2 (0.1^2 + 0.1^2) / 12 = 0.00333 kg m^2 on each axis),
# welded to tool0 at t = 5 s (plant_sim_ros/plant_sim_ros/payload.py); the controller is not
# told. Gains: adaptive_control_ros/config/ur5_<law>.yaml (KD, Lambda, Gamma), with the
# estimator of indirect and composite made faster to forget what it learnt before the pick-up:
# P(0) = 100 I, BGF bound k0 = 3e4, lambda0 = 300 1/s, filter lambda_f = 100 1/s. Chosen on
# 2026-12-25 by 46 in-process runs of this case (one gain at a time, then a 12-point grid over
# k0, lambda0 and lambda_f) for composite's three targets (back under 1 mm within 2 s, 5x
# better than frozen, mass within 5 % 2 s after the pick-up). What each does there: k0 most
# (1e3: 0.92 kg 2 s after the pick-up, 3e4: 2.03 kg, 1e5: 2.06 kg), lambda_f next (10: 0.77 kg,
# 100: 1.93 kg), P(0) nothing (BGF has forgotten it by 5 s), R little; raising k1 tracks better
# and estimates worse. The former k0 = 1e4, lambda0 = 100, lambda_f = 50 gave 1.89 kg, and the
# shipped k0 = 10, lambda_f = 10 0.4 kg. Off this case, in process: 1 kg and 4 kg picked up at
# 5 s, 1.015 and 4.025 kg 2 s after; 2 kg at 4 s, 1.98 kg; 2 kg at 6 s, 0.80 kg (-60 %; the
# path after 6 s hardly excites the payload's direction, every gain tried stays far off there,
# and the estimate reaches 2.05 kg by 10 s): the mass target holds where the path excites it.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init ur5_payload "$@"
DURATION="${UR5_PAYLOAD_DURATION:-10.0}"
PICKUP="${UR5_PAYLOAD_AT:-5.0}"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/ur5.yaml" -p "payload_mass:=2.0" -p "payload_com:=[0.0, 0.0, 0.05]"
       -p "payload_inertia:=[0.0033333333333333335, 0.0033333333333333335, 0.0033333333333333335]"
       -p "payload_attach_time:=$PICKUP")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/ur5_fourier.yaml")
ESTIMATOR=(-p "p0:=[100.0]" -p "k0:=30000.0" -p "lambda0:=300.0" -p "lambda_f:=100.0")
for law in computed_torque direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/ur5_$law.yaml" -p "a0_model_scale:=1.0")
  case "$law" in indirect|composite) CONTROLLER+=("${ESTIMATOR[@]}") ;; esac
  run_case "$law" "$DURATION"
done
analyze_cases "computed_torque direct indirect composite" --windows "0:$PICKUP" "$PICKUP:"
