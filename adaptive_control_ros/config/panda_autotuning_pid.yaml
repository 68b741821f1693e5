# Auto-tuning inverse-optimal PID (Choi et al. 2003 eq. 12-13, 16-17) on the Franka Panda:
# tau_i = (K^_i + gamma^-2) s_i, K^_i' = Gamma_i s_i^2 while |s_i| > Kp_i |e_i|_t.
# The sampled-data limit (T = 1 ms) bounds every joint's velocity gain by 7.898 N m s/rad:
# 0.9 x 2 lambda_min(M) / T, lambda_min(M) = 0.0044 kg m^2 (the wrist) over the workspace.
# Pair with plant_sim_ros/config/panda.yaml (at rest at the path's start) and
# trajectory_ros/config/panda_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 1.4e-03 rad, last 20 % 8.1e-04 rad,
# largest |q_i - q_d,i| 8.5e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: autotuning_pid
    model: panda
    K: [0.5]                                    # K^(0): a start far below the limit
    K_max: [3.5]                                # K_max + gamma^-2 = 7.5 N m s/rad, within the
                                                # limit
    # as the fixed-gain PID (panda_pid.yaml)
    Kp: [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 100.0]
    # as the fixed-gain PID
    KI: [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 100.0]
    gamma: 0.5                                  # seed: gamma^-2 = 4
    target_error: [0.001]                       # |e_i|_t [rad]: no tuning while |s_i| <= Kp_i
                                                # |e_i|_t (the seed's 0.02 rad is coarse for an arm)
    tuning_rate: [3000.0]                       # Gamma_i, as arm3_autotuning_pid.yaml
    integral_limit: [1.0]                       # anti-windup clamp on int(e) [rad s]
    limit_action: refuse
