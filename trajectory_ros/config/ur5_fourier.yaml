# Excitation path for the UR5: a finite Fourier series per joint (Swevers et al. 1997), 5
# harmonics of w_f = 0.15 pi rad/s (period 13.33 s, Gaz et al., RA-L 2019), one period, at rest
# at both ends. Position and velocity limits from ur5_robot.urdf; UR gives no joint acceleration
# limit (only torques): 5 rad/s^2, the conservative figure of ur_moveit_config's
# joint_limits.yaml. Every joint at 90 % of its tightest limit. Seed 10: the lowest condition
# number of the stacked base regressor (36 parameters, every 10 ms) among seeds 0-19, 22.6
# (seed 0: 31.1; median 28.7):
#   python -m adaptive_control_ros.model.excitation trajectory_ros/config/ur5_fourier.yaml --seeds 20
# Start the plant at q = center (the middle of each joint's range: 0), at rest.
/**:
  ros__parameters:
    trajectory: fourier
    model: ur5
    harmonics: 5
    base_frequency: 0.47123889803846897
    periods: 1
    seed: 10
    acceleration_limit: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    margin: 0.9
    start_time: 0.0
    time_scale: 1.0
