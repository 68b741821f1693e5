# Self-tuning regulator (Nicosia & Tomei 1993, Theorem 2) on the Franka Panda, here on a moving
# q_d: u = -l1^ z (1 + q'^T q') + theta^, z = q' + K (q - q_d), theta^' = -Gamma z,
# l1^' = (1 + q'^T q') |z|^2. A set-point law (z has no q_d'): on the path q lags q_d by
# about q_d' / K, hence K near the rate limit.
# The sampled-data limit (T = 1 ms) bounds every joint's velocity gain by 7.898 N m s/rad:
# 0.9 x 2 lambda_min(M) / T, lambda_min(M) = 0.0044 kg m^2 (the wrist) over the workspace.
# The law itself caps its velocity gain l1^ (1 + q'^T q') at that limit at every step, so
# speed_bound 0 (l1^ <= l1_max within the limit) is what the check needs.
# Pair with plant_sim_ros/config/panda.yaml (at rest at the path's start) and
# trajectory_ros/config/panda_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 2.7e-03 rad, last 20 % 2.0e-03 rad,
# largest |q_i - q_d,i| 9.5e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: self_tuning
    model: panda
    # 1/s: below the rate limit 1800
    K: [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 300.0]
    l1_initial: 5.0                             # l1^(0) [N m s/rad]
    l1_max: 7.8                                 # within the limit
    theta_initial: [0.0]                        # theta^(0) [N m]: no model (gravity is learnt)
    estimate_rate: [5.0]                        # Gamma_i [N m/rad]: theta^ integrates z; below
                                                # d^2 / lambda_max(M) = 13 (PI on z stable on the
                                                # heaviest mode, lambda_max(M) = 4.7 kg m^2)
    speed_bound: 0.0
    limit_action: refuse
