# Report (seed 002), TR-robot: payload on a circle of radius 0.3 m centred at (0, 0.375) m,
# report eq. 3.5-3.10, w = 1 rad/s (the reading the simulation check favours; the report's
# table of ideal initial velocities would give w = 10 rad/s). Start the plant at
# x = r - l sqrt(3)/2 = -0.349519 m, phi = pi/6, at rest: the circle's start point.
/**:
  ros__parameters:
    trajectory: tr_circle
    model: tr_robot
    radius: 0.3
    center: [0.0, 0.375]
    omega: 1.0
    start_time: 0.0
    time_scale: 1.0
