# TR-robot of the report (seed 002), initial state on the payload circle at t = 0:
# x = r - l sqrt(3)/2 = 0.3 - 0.75 sqrt(3)/2, phi = pi/6, at rest.
plant:
  ros__parameters:
    model: tr_robot
    mode: lockstep
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [-0.34951905283832895, 0.5235987755982988]
    initial_velocity: [0.0, 0.0]
