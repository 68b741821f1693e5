# 3-DOF arm (Choi, Nicosia-Tomei seeds), at rest at q = 0.
plant:
  ros__parameters:
    model: arm3
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [0.0, 0.0, 0.0]
