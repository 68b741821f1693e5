# Robust tracking with disturbance attenuation (Nicosia & Tomei 1993, Theorem 1, eq. 29)
# on the UR5: u = -[k0 + k1 (q'^T q' + q_d'^T q_d')] e2, e2 = (q' - q_d') + k (q - q_d).
# The sampled-data limit (T = 1 ms) bounds every joint's velocity gain by 28.48 N m s/rad:
# 0.9 x 2 lambda_min(M) / T, lambda_min(M) = 0.0158 kg m^2 (the wrist) over the workspace.
# Pair with plant_sim_ros/config/ur5.yaml (at rest at the path's start) and
# trajectory_ros/config/ur5_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 8.8e-04 rad, last 20 % 1.0e-03 rad,
# largest |q_i - q_d,i| 5.4e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: robust
    model: ur5
    k0: 20.0                                    # N m s/rad
    k1: 0.2                                     # N m s^3/rad^3: k0 + 2 k1 speed_bound^2 = 27.7,
                                                # within the limit
    k: 1000.0                                   # 1/s, the seed's 1000: below the rate limit 1800
    speed_bound: 4.4                            # rad/s: the path's largest |q'| (Euclidean)
    limit_action: refuse
