# Report (seed 002), rigid XY-table: x_d = 0.5 - 0.25 cos 2 pi t, y_d = 0.5 + 0.25 sin 2 pi t (m)
# (eq. 4.10-4.11) as belt-wheel angles phi1 = x / rx, phi3 = y / ry, rx = ry = 0.01 m.
# Ideal initial state (appendix E): phi1 = 25, phi3 = 50 rad, phi1' = 0, phi3' = 50 pi rad/s.
# The same file serves xy_table_flexible (model: xy_table_flexible; phi2 follows phi1); the
# experiments on the table ran at omega = 0.5 pi rad/s.
/**:
  ros__parameters:
    trajectory: xy_circle
    model: xy_table
    radius: 0.25
    center: [0.5, 0.5]
    omega: 6.283185307179586
    wheel_radius: [0.01, 0.01]
    start_time: 0.0
    time_scale: 1.0
