# 3-DOF arm on Choi's six-line path (9 s, three laps): a fixed inverse-optimal PID
# tau = (K + gamma^-2) s tuned by Optuna (K per joint, Kp, KI shared; Choi's C2 Kp^2 > 2 KI
# and the sampled-data limit on K refuse what they must) against Choi's auto-tuning PID
# (arm3_autotuning_pid.yaml, K^ tuned on line from 0.1) and the fixed PID of arm3_pid.yaml
# (K = the K^ the auto-tuner reaches: the baseline). Objective: RMS of |e| over [3, 9] s.
name: arm3_pid_vs_autotuning
plant:
  file: plant_sim_ros/config/arm3_choi.yaml
  set: {effort_limit: [500.0, 500.0, 500.0]}
reference: {file: trajectory_ros/config/arm_lines.yaml}
law: {file: adaptive_control_ros/config/arm3_pid.yaml}
duration: 9.0
metric:
  window: [3.0, 9.0]
  weights: {rms_position_error: 1.0}
  settling_threshold: 0.02
  diverged_above: 3.0
tune:
  trials: 24
  seed: 3
  space:
    K: {low: 1.0, high: 2000.0, log: true, per_joint: true}
    Kp: {low: 5.0, high: 200.0, log: true}
    KI: {low: 10.0, high: 5000.0, log: true}
  compare:
    - {name: autotuning_pid, file: adaptive_control_ros/config/arm3_autotuning_pid.yaml}
