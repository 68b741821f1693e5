# 3-DOF arm at rest at q = 0 (Nicosia-Tomei self-tuning regulator start; a singular pose,
# elbow straight, harmless for a joint-space set-point).
plant:
  ros__parameters:
    model: arm3
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [0.0, 0.0, 0.0]
