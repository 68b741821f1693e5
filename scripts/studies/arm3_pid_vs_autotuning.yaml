# 3-DOF arm on Choi's six-line path (9 s, three laps), robust: a fixed inverse-optimal PID
# tau = (K + gamma^-2) s tuned by Optuna (K per joint, Kp, KI shared; Choi's C2 Kp^2 > 2 KI
# and the sampled-data limit on K refuse what they must) for the worst case over a payload
# carried by the forearm: its mass 6 kg (the MJCF's, no payload), 7.5, 9 and 12 kg (a payload
# of 1.5, 3 and 6 kg at the forearm's centre of mass, unknown to the laws). Against Choi's
# auto-tuning PID (arm3_autotuning_pid.yaml, K^ tuned on line from 0.1: the seed's argument
# for auto-tuning), the fixed PID of arm3_pid.yaml (K = the K^ the auto-tuner reaches: the
# baseline) and the nominal tune's best fixed PID (docs/studies.md, the 4 digits printed), all
# at the same four payloads. Objective: the largest RMS of |e| over [3, 9] s.
name: arm3_pid_vs_autotuning
plant:
  file: plant_sim_ros/config/arm3_choi.yaml
  set:
    effort_limit: [500.0, 500.0, 500.0]
    mass_schedule_body: forearm
    mass_schedule: [6.0, 0.0, 0.0]
reference: {file: trajectory_ros/config/arm_lines.yaml}
law: {file: adaptive_control_ros/config/arm3_pid.yaml}
duration: 9.0
metric:
  window: [3.0, 9.0]
  weights: {rms_position_error: 1.0}
  settling_threshold: 0.02
  diverged_above: 3.0
tune:
  trials: 48
  seed: 3
  space:
    K: {low: 1.0, high: 2000.0, log: true, per_joint: true}
    Kp: {low: 5.0, high: 200.0, log: true}
    KI: {low: 10.0, high: 5000.0, log: true}
  conditions:
    grid: {"mass_schedule[0]": [6.0, 7.5, 9.0, 12.0]}
  reduce: worst
  compare:
    - {name: autotuning_pid, file: adaptive_control_ros/config/arm3_autotuning_pid.yaml}
    - name: nominal_tune
      file: adaptive_control_ros/config/arm3_pid.yaml
      set: {K: [191.7, 140.4, 245.3], Kp: [28.85, 28.85, 28.85], KI: [407.7, 407.7, 407.7]}
