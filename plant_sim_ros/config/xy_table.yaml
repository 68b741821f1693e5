# Rigid XY-table (report), at rest at the circle's start: x = 0.25 m, y = 0.5 m
# (phi = x / rx, rx = 0.01 m).
plant:
  ros__parameters:
    model: xy_table
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [25.0, 50.0]
