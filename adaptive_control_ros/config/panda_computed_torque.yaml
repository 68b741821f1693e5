# Computed torque on the Franka Panda with the URDF's own inertial parameters (a^ fixed, report
# appendix H.3): tau = Y(q, q', q_r', q_r'') a - KD s, a = the 50 base parameters of
# panda.urdf. The plant simulates the same URDF: the baseline with an exact model. With
# a0_model_scale 0.7 (a model 30 % low, the adaptive laws' start) the RMS error over the
# path is 1.1e-2 rad.
# Pair with plant_sim_ros/config/panda.yaml (at rest at the path's start) and
# trajectory_ros/config/panda_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 8.7e-05 rad, last 20 % 8.1e-05 rad,
# largest |q_i - q_d,i| 3.1e-04 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: computed_torque
    model: panda
    # KD [N m s/rad]: joint 3's M_33 falls to 0.07 kg m^2 and the wrist's M_ii to 0.007-0.05,
    # and they couple: T rho(M^-1 KD) = 1.43 against the sampled-data limit 1.8 (50 1/s x the
    # largest M_ii, [180, 180, 75, 50, 3, 3, 0.35], gives 7.7)
    kd: [40.0, 40.0, 10.0, 40.0, 2.0, 2.0, 2.0]
    lam: [20.0]                                 # Lambda [1/s]: on s = 0, q~ decays in 50 ms
    a0_model_scale: 1.0                         # a = 1.0 x the URDF's base parameters (a0 = 0)
