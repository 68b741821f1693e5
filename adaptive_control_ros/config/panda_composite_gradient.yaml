# Composite adaptive control of the Franka Panda with the gradient estimator:
# a^' = -k1 P (Y^T s + W^T R e) (report eq. 2.25, 3.11) over the 50 base parameters of
# panda.urdf, starting 30 % low. Estimator: gradient (P = P(0) throughout, eq. 2.16).
# Pair with plant_sim_ros/config/panda.yaml (at rest at the path's start) and
# trajectory_ros/config/panda_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 3.6e-04 rad, last 20 % 1.9e-04 rad,
# largest |q_i - q_d,i| 3.4e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: composite
    model: panda
    # KD [N m s/rad]: joint 3's M_33 falls to 0.07 kg m^2 and the wrist's M_ii to 0.007-0.05,
    # and they couple: T rho(M^-1 KD) = 1.43 against the sampled-data limit 1.8 (50 1/s x the
    # largest M_ii, [180, 180, 75, 50, 3, 3, 0.35], gives 7.7)
    kd: [40.0, 40.0, 10.0, 40.0, 2.0, 2.0, 2.0]
    lam: [20.0]                                 # Lambda [1/s]: on s = 0, q~ decays in 50 ms
    a0_model_scale: 0.7                         # a^(0) = 0.7 x the URDF's base parameters (30 %
                                                # low; a0 = 0)
    estimator: gradient
    p0: [1.0]                                   # P(0) = I
    lambda_f: 10.0                              # prediction filter lambda_f / (p + lambda_f)
                                                # [1/s] (report eq. 2.10)
    k1: 10.0                                    # scale of the adaptation law (eq. 3.11, 3.12)
    r: [1.0]                                    # R = I: weight of the prediction error (eq. 2.25)
