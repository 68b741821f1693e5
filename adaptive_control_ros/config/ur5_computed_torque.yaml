# Computed torque on the UR5 with the URDF's own inertial parameters (a^ fixed, report
# appendix H.3): tau = Y(q, q', q_r', q_r'') a - KD s, a = the 36 base parameters of
# ur5_robot.urdf. The plant simulates the same URDF: the baseline with an exact model. With
# a0_model_scale 0.7 (a model 30 % low, the adaptive laws' start) the RMS error over the
# path is 2.2e-3 rad.
# Pair with plant_sim_ros/config/ur5.yaml (at rest at the path's start) and
# trajectory_ros/config/ur5_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 6.3e-05 rad, last 20 % 5.0e-05 rad,
# largest |q_i - q_d,i| 1.5e-04 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: computed_torque
    model: ur5
    kd: [200.0, 200.0, 50.0, 15.0, 15.0, 15.0]  # KD [N m s/rad]: about 50 1/s x the largest M_ii
                                                # over the workspace on the shoulder and elbow
                                                # (4.2, 4.0, 0.87 kg m^2), 15 on the wrist (M_ii
                                                # 0.017-0.26 kg m^2): T rho(M^-1 KD) = 1.10, within
                                                # the sampled-data limit 1.8
    lam: [20.0]                                 # Lambda [1/s]: on s = 0, q~ decays in 50 ms
    a0_model_scale: 1.0                         # a = 1.0 x the URDF's base parameters (a0 = 0)
