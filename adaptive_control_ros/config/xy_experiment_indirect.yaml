# XY-table experiment gains (report section 5.3 and appendix G), in joint units: KD = diag(6000, 3600)
# and Lambda = 18 I at the end effector, i.e. poles at -18 with the nominal a = [4e-3, 4e-4,
# 0.5, 0.15] (KD = 18 a_nom), a^(0) = a_nom / 2 (situation 2), sample time 5 ms. The printed
# adaptation gains are illegible: Gamma = P(0) = diag(a_nom^2) (as docs/observer.md).
/**:
  ros__parameters:
    controller: indirect
    model: xy_table
    control_period: 0.005
    parameterisation: seed
    kd: [0.072, 0.0072]
    lam: [18.0, 18.0]
    a0: [2.0e-3, 2.0e-4, 0.25, 0.075]
    estimator: efls            # report 5.3: exponential forgetting in the experiments
    p0: [1.6e-5, 1.6e-7, 0.25, 0.0225]
    lambda0: 0.1
    k0: 1.0e9
    k1: 1.0
    lambda_f: 10.0
