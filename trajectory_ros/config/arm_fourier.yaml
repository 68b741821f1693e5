# Excitation path for arm3: a finite Fourier series per joint (Swevers et al. 1997), 5
# harmonics of w_f = 0.15 pi rad/s (period 13.33 s), one period, at rest at both ends. arm3.xml
# declares no limits: positions in [-pi, pi], 2 rad/s, 10 rad/s^2 (the generator's defaults);
# every joint at 90 % of its tightest limit (the velocity). Seed 1: the lowest condition number of
# the stacked base regressor (16 parameters, every 10 ms) among seeds 0-19, 20.1 (seed 0: 29.0;
# median 28.2):
#   python -m adaptive_control_ros.model.excitation trajectory_ros/config/arm_fourier.yaml --seeds 20
# Start the plant at q = center = 0, at rest.
/**:
  ros__parameters:
    trajectory: fourier
    model: arm3
    harmonics: 5
    base_frequency: 0.47123889803846897
    periods: 1
    seed: 1
    margin: 0.9
    start_time: 0.0
    time_scale: 1.0
