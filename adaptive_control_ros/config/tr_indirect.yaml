# Indirect adaptive control of the TR-robot with the BGF estimator, report section 3.4.1 and
# eq. 3.12: a^' = -k1 P W^T e, lambda_f = 10, lambda0 = 100, k1 = 10, P(0) = I. k0 is printed
# as "1"; the digest's simulation check reads it as 10 (with k0 = 1, a^1 is still 4.83 at 8 s).
/**:
  ros__parameters:
    controller: indirect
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
