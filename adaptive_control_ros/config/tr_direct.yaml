# Direct (Slotine-Li) adaptive control of the TR-robot, report section 3.4.1: Gamma = 1000 I
# (appendix C also 100 I and 3000 I), KD = 100 I, Lambda = 10 I, a^(0) = [3, 2, 2] in the report's
# parameters a1 = m1 + m2 + m3, a2 = m2 + m3/2, a3 = m2 + m3/3 (true [5, 2.5, 2.333]).
/**:
  ros__parameters:
    controller: direct
    model: tr_robot
    parameterisation: seed
    kd: [100.0, 100.0]
    lam: [10.0, 10.0]
    a0: [3.0, 2.0, 2.0]
    gamma: [1000.0, 1000.0, 1000.0]
