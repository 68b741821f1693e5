# Nicosia-Tomei 1993 (seed 001), Theorem 1 run: one straight tool line with a trapezoidal speed
# law peaking at 1.5 m/s: 0.8 m from (0.6, -0.4, 0.3) to (0.6, 0.4, 0.3) m, acceleration 5 m/s^2
# (0.3 s ramps, 0.233 s cruise, 0.833 s in all), then at rest at the end. Peak joint speeds
# 2.5, 0.51, 1.24 rad/s. Start the plant at q = [-0.588003, -0.617584, 1.510760] rad, at rest.
/**:
  ros__parameters:
    trajectory: arm_trapezoid_line
    model: arm3
    waypoints: [0.6, -0.4, 0.3, 0.6, 0.4, 0.3]
    peak_speed: 1.5
    acceleration: 5.0
    initial_guess: [0.0, -0.5, 1.2]
    min_singular_value: 0.1
    tool_frame: tool
    start_time: 0.0
    time_scale: 1.0
