# Indirect adaptive control of the rigid XY-table from a^(0) = 0 with BGF (report section 4.3.1
# prints lambda_f = 10, k1 = 1, k0 = 1 and a P(0) that is not legible). Chosen here:
# P(0) = diag(1e-4, 1e-5, 1, 1) (scaled to the parameters), lambda0 = 10, k0 = 2 and k1 = 10:
# the digest's check found indirect worst at the printed scale and best at 10-100x it.
/**:
  ros__parameters:
    controller: indirect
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
    k1: 10.0
