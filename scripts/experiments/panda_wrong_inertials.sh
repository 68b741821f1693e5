#!/usr/bin/env bash
# panda_wrong_inertials: the Panda on its Fourier excitation path, the plant the true URDF, the
# controller's model a copy of it with every link's mass and inertia off by a factor drawn
# uniformly from [0.5, 1.5] (seed 0; issue 25): computed torque with that wrong model, direct,
# indirect and composite starting from it, 10 s.
# usage: panda_wrong_inertials.sh [--out DIR] [--no-isolation] [--composed]   (default DIR: results/panda_wrong_inertials)
# PANDA_WRONG_DURATION (sim s) shortens the run for a test (default 10.0).
#
# The wrong model is a file, DIR/panda_wrong.urdf (adaptive_control_ros.model.perturb: the same
# kinematics and meshes, the fingers fixed closed as the plant locks them; DIR/factors.txt lists
# each link's factor), given to the controller as model:=DIR/panda_wrong.urdf with
# a0_model_scale 1: a^(0) is that file's base parameters, and everything the controller derives
# from its model (the regressor's kinematics, the sampled-data check of KD) comes from the file
# a user would have, not from the truth. So does the check: on the wrong model the shipped KD
# of adaptive_control_ros/config/panda_<law>.yaml gives T max eig(M^-1 KD) = 2.32, beyond the
# limit 1.8, and is refused; every law here runs with 0.75 x that KD (1.74 on the wrong model).
# The other gains are the shipped ones.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
experiment_init panda_wrong_inertials "$@"
DURATION="${PANDA_WRONG_DURATION:-10.0}"
python -m adaptive_control_ros.model.perturb panda "$OUT/panda_wrong.urdf" --seed 0 --low 0.5 --high 1.5 \
  > "$OUT/factors.txt"
OBSERVER=()
PLANT=(--params-file "$CONFIG_PLANT/panda.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/panda_fourier.yaml")
for law in computed_torque direct indirect composite; do
  CONTROLLER=(--params-file "$CONFIG_CTRL/panda_$law.yaml" -p "model:=$OUT/panda_wrong.urdf"
              -p "a0_model_scale:=1.0" -p "kd:=[30.0, 30.0, 7.5, 30.0, 1.5, 1.5, 1.5]")
  run_case "$law" "$DURATION"
done
analyze_cases "computed_torque direct indirect composite" --windows 0:2 2:6 6: \
  --joints panda_joint1 panda_joint2 panda_joint3 panda_joint4 panda_joint5 panda_joint6 panda_joint7
