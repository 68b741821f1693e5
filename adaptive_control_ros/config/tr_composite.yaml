# Composite adaptive control of the TR-robot with the BGF estimator, report section 3.4.1 and
# eq. 3.11: a^' = -k1 P (Y^T s + W^T R e), R = I, lambda_f = 10, lambda0 = 100, k1 = 10,
# P(0) = I, k0 = 10 (printed "1", read as 10: see tr_indirect.yaml).
/**:
  ros__parameters:
    controller: composite
    model: tr_robot
    parameterisation: seed
    kd: [100.0, 100.0]
    lam: [10.0, 10.0]
    a0: [3.0, 2.0, 2.0]
    estimator: bgf
    p0: [1.0, 1.0, 1.0]
    lambda_f: 10.0
    lambda0: 100.0
    k0: 10.0
    k1: 10.0
    r: [1.0, 1.0]
