# Direct adaptive control of the rigid XY-table from a^(0) = 0 (report section 4.3.1). The OCR
# shows Gamma as "7.5*10-~ ... 5*10-'": read as diag(7.5e-6, 7.5e-7, 0.5, 0.05), the y entries
# scaled with the y inertia and friction (an assumption: stable at 1 ms, converges; see
# docs/adaptive_control.md). Gains KD, Lambda as in xy_computed_torque.yaml.
/**:
  ros__parameters:
    controller: direct
    model: xy_table
    parameterisation: seed
    kd: [0.074, 0.00776]
    lam: [5.0, 5.0]
    a0: [0.0, 0.0, 0.0, 0.0]
    gamma: [7.5e-6, 7.5e-7, 0.5, 0.05]
