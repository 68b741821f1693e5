# Direct (Slotine-Li) adaptive control of the Franka Panda: a^' = -Gamma Y^T s (report eq. 2.4)
# over the 50 base parameters of panda.urdf, starting 30 % low.
# Pair with plant_sim_ros/config/panda.yaml (at rest at the path's start) and
# trajectory_ros/config/panda_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 2.9e-04 rad, last 20 % 2.3e-04 rad,
# largest |q_i - q_d,i| 3.6e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: direct
    model: panda
    # KD [N m s/rad]: joint 3's M_33 falls to 0.07 kg m^2 and the wrist's M_ii to 0.007-0.05,
    # and they couple: T rho(M^-1 KD) = 1.43 against the sampled-data limit 1.8 (50 1/s x the
    # largest M_ii, [180, 180, 75, 50, 3, 3, 0.35], gives 7.7)
    kd: [40.0, 40.0, 10.0, 40.0, 2.0, 2.0, 2.0]
    lam: [20.0]                                 # Lambda [1/s]: on s = 0, q~ decays in 50 ms
    a0_model_scale: 0.7                         # a^(0) = 0.7 x the URDF's base parameters (30 %
                                                # low; a0 = 0)
    gamma: [10.0]                               # Gamma = 10 I: with 1 the 30 % error is undone
                                                # slowly (RMS 1.1e-3 rad over the path), 100
                                                # diverges
