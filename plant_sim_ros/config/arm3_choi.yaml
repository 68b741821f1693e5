# 3-DOF arm at rest at the start of the Choi hexagon (trajectory_ros config/arm_lines.yaml).
plant:
  ros__parameters:
    model: arm3
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [0.0, -0.159266, 1.191787]
