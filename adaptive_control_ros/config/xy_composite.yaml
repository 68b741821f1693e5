# Composite adaptive control of the rigid XY-table from a^(0) = 0 with BGF, R = I (report
# section 4.3.1); P(0), lambda0, k0 as in xy_indirect.yaml, k1 = 1 (with k1 = 10 the tracking
# term, integrated explicitly, destabilises the light y axis at 1 ms).
/**:
  ros__parameters:
    controller: composite
    model: xy_table
    parameterisation: seed
    kd: [0.074, 0.00776]
    lam: [5.0, 5.0]
    a0: [0.0, 0.0, 0.0, 0.0]
    estimator: bgf
    p0: [1.0e-4, 1.0e-5, 1.0, 1.0]
    lambda_f: 10.0
    lambda0: 10.0
    k0: 2.0
    k1: 1.0
    r: [1.0, 1.0]
