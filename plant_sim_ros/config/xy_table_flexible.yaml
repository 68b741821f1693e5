# Flexible XY-table: x wheels joined by a torsion spring of stiffness k (N m/rad).
plant:
  ros__parameters:
    model: xy_table_flexible
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [25.0, 25.0, 50.0]
    spring_stiffness: 10.0
