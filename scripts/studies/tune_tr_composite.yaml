# Composite adaptive control (BGF estimator) on the TR-robot circle: kd, Lambda, k1, lambda0
# and lambda_f tuned by Optuna TPE against the report's gains (tr_composite.yaml: kd = 100,
# Lambda = 10, k1 = 10, lambda0 = 100, lambda_f = 10). Objective: RMS of |e| over [1, 6] s.
# KD beyond the law's sampled-data limit at T = 1 ms is refused (recorded, never run).
name: tune_tr_composite
plant: {file: plant_sim_ros/config/tr_robot.yaml}
reference: {file: trajectory_ros/config/tr_circle.yaml}
law: {file: adaptive_control_ros/config/tr_composite.yaml}
duration: 6.0
metric:
  window: [1.0, 6.0]
  weights: {rms_position_error: 1.0}
  settling_threshold: 1.0e-4
  diverged_above: 1.0
tune:
  trials: 40
  seed: 15
  space:
    kd: {low: 10.0, high: 2000.0, log: true}
    lam: {low: 1.0, high: 100.0, log: true}
    k1: {low: 0.1, high: 100.0, log: true}
    lambda0: {low: 1.0, high: 1000.0, log: true}
    lambda_f: {low: 0.1, high: 100.0, log: true}
