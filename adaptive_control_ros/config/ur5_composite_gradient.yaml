# Composite adaptive control of the UR5 with the gradient estimator:
# a^' = -k1 P (Y^T s + W^T R e) (report eq. 2.25, 3.11) over the 36 base parameters of
# ur5_robot.urdf, starting 30 % low. Estimator: gradient (P = P(0) throughout, eq. 2.16).
# Pair with plant_sim_ros/config/ur5.yaml (at rest at the path's start) and
# trajectory_ros/config/ur5_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 1.4e-04 rad, last 20 % 7.1e-05 rad,
# largest |q_i - q_d,i| 3.1e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: composite
    model: ur5
    kd: [200.0, 200.0, 50.0, 15.0, 15.0, 15.0]  # KD [N m s/rad]: about 50 1/s x the largest M_ii
                                                # over the workspace on the shoulder and elbow
                                                # (4.2, 4.0, 0.87 kg m^2), 15 on the wrist (M_ii
                                                # 0.017-0.26 kg m^2): T rho(M^-1 KD) = 1.10, within
                                                # the sampled-data limit 1.8
    lam: [20.0]                                 # Lambda [1/s]: on s = 0, q~ decays in 50 ms
    a0_model_scale: 0.7                         # a^(0) = 0.7 x the URDF's base parameters (30 %
                                                # low; a0 = 0)
    estimator: gradient
    p0: [1.0]                                   # P(0) = I
    lambda_f: 10.0                              # prediction filter lambda_f / (p + lambda_f)
                                                # [1/s] (report eq. 2.10)
    k1: 10.0                                    # scale of the adaptation law (eq. 3.11, 3.12)
    r: [1.0]                                    # R = I: weight of the prediction error (eq. 2.25)
