# Computed torque on the rigid XY-table with the true a = [3.7e-3, 3.88e-4, 0.447, 0.154]
# (report eq. 4.2). KD = 2 beta w0 [a1, a2], Lambda = w0 / (2 beta) with w0 = 10 rad/s, beta = 1
# (report section 4.3.1, printed "20 * 3.7" and "20 * 3.88"). Measured: 0.15 / 0.36 mm RMS (x / y)
# on the 1 Hz circle, the cost of holding the effort over 1 ms.
/**:
  ros__parameters:
    controller: computed_torque
    model: xy_table
    parameterisation: seed
    kd: [0.074, 0.00776]
    lam: [5.0, 5.0]
    a0: [3.7e-3, 3.88e-4, 0.447, 0.154]
