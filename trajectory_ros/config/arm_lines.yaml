# Choi et al. 2003 (seed 000): six straight tool segments, fast (joint speeds about 3 rad/s):
# a hexagon of radius about 0.36 m in a plane tilted 45 degrees, centred at (0.5, 0, 0.3) m,
# six 0.5 s rest-to-rest quintic segments, repeated (period 3 s). Peak joint speeds
# 2.92, 2.72, 2.55 rad/s; smallest Jacobian singular value 0.25 m/rad. Start the plant at the
# first way-point: q = [0, -0.159266, 1.191787] rad (elbow up), at rest.
/**:
  ros__parameters:
    trajectory: arm_lines
    model: arm3
    waypoints: [0.75, 0.0, 0.05,
                0.63, 0.31, 0.17,
                0.37, 0.31, 0.43,
                0.25, 0.0, 0.55,
                0.37, -0.31, 0.43,
                0.63, -0.31, 0.17]
    segment_time: 0.5
    closed: true
    initial_guess: [0.0, -0.5, 1.2]
    min_singular_value: 0.1
    tool_frame: tool
    start_time: 0.0
    time_scale: 1.0
