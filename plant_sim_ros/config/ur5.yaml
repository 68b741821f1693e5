# UR5 (example-robot-data's ur5_robot.urdf): six motors at the URDF's effort limits
# (150 N m on the shoulder and elbow, 28 N m on the wrist), contacts off. Initial state: the
# start of the Fourier excitation path (trajectory_ros/config/ur5_fourier.yaml), the middle of
# every joint's range, q = 0 (the path's q_d(0) is 0 to 3e-16), at rest.
plant:
  ros__parameters:
    model: ur5
    mode: lockstep
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
