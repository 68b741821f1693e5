# Excitation path for the Franka Panda's 7 arm joints (fingers locked): a finite Fourier series
# per joint (Swevers et al. 1997) with Gaz et al. (RA-L 2019)'s 5 harmonics of
# w_f = 0.15 pi rad/s (period 13.33 s), one period, at rest at both ends. Position and velocity
# limits from panda.urdf; acceleration limits from Franka's datasheet (the URDF has none);
# every joint at 90 % of its tightest limit. Seed 12: the lowest condition number of the stacked
# base regressor (50 parameters, every 10 ms) among seeds 0-19, 39.2 (seed 0: 49.9; median 57.1):
#   python -m adaptive_control_ros.model.excitation trajectory_ros/config/panda_fourier.yaml --seeds 20
# Start the plant at q = center (the middle of each joint's range), at rest.
/**:
  ros__parameters:
    trajectory: fourier
    model: panda
    harmonics: 5
    base_frequency: 0.47123889803846897
    periods: 1
    seed: 12
    acceleration_limit: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
    margin: 0.9
    start_time: 0.0
    time_scale: 1.0
