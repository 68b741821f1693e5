# The UR5 (example-robot-data's URDF) on its Fourier excitation path picks up an unknown
# payload of 0 to 5 kg at t = 5 s (the ur5_payload experiment's payload shape: centre of mass
# 5 cm along tool0's z, the inertia of a 10 cm cube of 2 kg), direct adaptive control starting
# from the URDF's own base parameters (a0_model_scale 1: the payload is the only unknown). KD
# per joint, Lambda and Gamma tuned by Optuna TPE for two objectives, each the worst over the
# six payloads: RMS |e| and RMS effort over [5, 10] s (after the pick-up); best.yaml: the least
# effort within 10 % of the front's least error. Against the URDF config's gains (the
# baseline) and the nominal tune's pick (ur5_payload_nominal.yaml, 2 kg only) at the same
# payloads.
name: ur5_payload_robust
plant:
  file: plant_sim_ros/config/ur5.yaml
  set:
    payload_mass: 2.0
    payload_com: [0.0, 0.0, 0.05]
    payload_inertia: [0.0033333333333333335, 0.0033333333333333335, 0.0033333333333333335]
    payload_attach_time: 5.0
reference: {file: trajectory_ros/config/ur5_fourier.yaml}
law:
  file: adaptive_control_ros/config/ur5_direct.yaml
  set: {a0_model_scale: 1.0}
duration: 10.0
metric:
  window: [5.0, 10.0]
  weights: {rms_position_error: 1.0}
  settling_threshold: 1.0e-3
  diverged_above: 1.0
tune:
  trials: 32
  seed: 5
  space:
    "kd[0]": {low: 50.0, high: 600.0, log: true}   # shoulder pan, lift, elbow: M_ii up to 4.2
    "kd[1]": {low: 50.0, high: 600.0, log: true}
    "kd[2]": {low: 10.0, high: 150.0, log: true}
    "kd[3]": {low: 3.0, high: 40.0, log: true}     # the wrist: M_ii 0.017-0.26 kg m^2
    "kd[4]": {low: 3.0, high: 40.0, log: true}
    "kd[5]": {low: 3.0, high: 40.0, log: true}
    lam: {low: 5.0, high: 80.0, log: true}
    gamma: {low: 1.0, high: 50.0, log: true}
  conditions:
    grid: {payload_mass: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]}
  reduce: worst
  objectives: [rms_position_error, rms_effort]
  choose: {least: rms_effort, within: {rms_position_error: 0.1}}
  compare:
    - name: nominal_tune   # ur5_payload_nominal's pick (trial 17), 4 significant digits
      file: adaptive_control_ros/config/ur5_direct.yaml
      set: {a0_model_scale: 1.0, kd: [223.7, 518.7, 10.05, 22.42, 3.182, 13.40], lam: [72.31],
            gamma: [15.24]}
