# Composite adaptive control (BGF estimator) on the TR-robot circle, kd, Lambda, k1, lambda0
# and lambda_f tuned by Optuna TPE for the worst case over unmodelled viscous damping b on phi
# in [0, 50] N m s/rad and a constant payload mass of 1 to 3 kg (3 x 3 conditions; the law
# starts from the report's a^(0) = [3, 2, 2] whatever the mass). Objective: the largest RMS of
# |e| over [1, 6] s of the nine. Against the report's gains (the baseline) and the nominal
# tune's best gains (tune_tr_composite, docs/studies.md section 1, to the 4 digits printed
# there) at the same conditions.
name: tr_composite_robust
plant:
  file: plant_sim_ros/config/tr_robot.yaml
  set:
    joint_damping: [0.0, 0.0]
    mass_schedule_body: payload
    mass_schedule: [2.0, 0.0, 0.0]   # nominal: 2 kg (the MJCF's), constant
reference: {file: trajectory_ros/config/tr_circle.yaml}
law: {file: adaptive_control_ros/config/tr_composite.yaml}
duration: 6.0
metric:
  window: [1.0, 6.0]
  weights: {rms_position_error: 1.0}
  settling_threshold: 1.0e-4
  diverged_above: 1.0
tune:
  trials: 24
  seed: 15
  space:
    kd: {low: 10.0, high: 2000.0, log: true}
    lam: {low: 1.0, high: 100.0, log: true}
    k1: {low: 0.1, high: 100.0, log: true}
    lambda0: {low: 1.0, high: 1000.0, log: true}
    lambda_f: {low: 0.1, high: 100.0, log: true}
  conditions:
    grid:
      "joint_damping[1]": [0.0, 25.0, 50.0]
      "mass_schedule[0]": [1.0, 2.0, 3.0]
  reduce: worst
  compare:
    - name: nominal_tune
      file: adaptive_control_ros/config/tr_composite.yaml
      set: {kd: [470.9, 470.9], lam: [62.02, 62.02], k1: 9.171, lambda0: 5.329, lambda_f: 2.677}
