# Inverse-optimal PID (Choi et al. 2003 eq. 4) on the Franka Panda with fixed gains:
# tau = (K + gamma^-2) s, s = e' + Kp e + KI int(e), e = q_d - q; no model.
# The sampled-data limit (T = 1 ms) bounds every joint's velocity gain by 7.898 N m s/rad:
# 0.9 x 2 lambda_min(M) / T, lambda_min(M) = 0.0044 kg m^2 (the wrist) over the workspace.
# Pair with plant_sim_ros/config/panda.yaml (at rest at the path's start) and
# trajectory_ros/config/panda_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 1.4e-03 rad, last 20 % 8.1e-04 rad,
# largest |q_i - q_d,i| 8.6e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: pid
    model: panda
    K: [3.5]                                    # K + gamma^-2 = 7.5 N m s/rad, within the limit
    # Kp [1/s]: position gain (K + 4) Kp = 7500 N m/rad on joints 1-4, lower on the wrist (M_ii
    # 0.007-0.06 kg m^2); below the rate limit 1800 1/s
    Kp: [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 100.0]
    # KI = Kp [1/s^2]: Kp^2 > 2 KI (Choi C2), and the PID stable on the heaviest mode: (K + 4)
    # Kp > lambda_max(M) KI, lambda_max(M) = 4.7 kg m^2 (KI = 2 Kp would fail it)
    KI: [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 100.0]
    gamma: 0.5                                  # seed: gamma^-2 = 4
    integral_limit: [1.0]                       # anti-windup clamp on int(e) [rad s]
    limit_action: refuse
