# Franka Panda (example-robot-data's panda.urdf): seven arm motors at the URDF's effort limits
# (87 N m on joints 1-4, 12 N m on 5-7), the URDF's joint damping (0.003 N m s/rad), contacts
# off; the two finger joints are locked closed (still published in /joint_states).
# Initial state: the start of the Fourier excitation path (trajectory_ros/config/
# panda_fourier.yaml), the middle of every joint's range, at rest. q = 0 is not a valid start:
# joint 4's range is [-3.0718, -0.0698] rad and joint 6's [-0.0175, 3.7525] rad, so their
# middles are -1.5708 and 1.8675 rad.
plant:
  ros__parameters:
    model: panda
    mode: lockstep
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [0.0, 0.0, 0.0, -1.5708, 0.0, 1.8675, 0.0]
    initial_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
