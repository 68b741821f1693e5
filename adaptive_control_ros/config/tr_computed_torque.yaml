# Computed torque on the TR-robot (report appendix H.3: the Slotine-Li law without adaptation),
# tau = Y(q, q', q_r', q_r'') a - KD s, with the true a = [m1 + m2 + m3, m2 + m3/2, m2 + m3/3]
# of tr_robot.xml. Measured (in-process, 1 ms): |q~| <= 1.8e-6 m after 1 s; with 2 a the x error
# grows to 1.6e-3 m but stays bounded (the report's "unstable" was on the real XY-table).
/**:
  ros__parameters:
    controller: computed_torque
    model: tr_robot
    parameterisation: seed
    kd: [100.0, 100.0]
    lam: [10.0, 10.0]
    a0: [5.0, 2.5, 2.3333333333333335]
