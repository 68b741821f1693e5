# TR-robot with viscous damping b = 100 N m s/rad on phi, unknown to the controller (report).
plant:
  ros__parameters:
    model: tr_robot
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [-0.34951905283832895, 0.5235987755982988]
    joint_damping: [0.0, 100.0]
