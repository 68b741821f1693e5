# 3-DOF arm at rest at the start of the Nicosia-Tomei straight line (arm_trapezoid_line.yaml).
plant:
  ros__parameters:
    model: arm3
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [-0.588003, -0.617584, 1.510760]
