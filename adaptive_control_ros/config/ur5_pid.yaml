# Inverse-optimal PID (Choi et al. 2003 eq. 4) on the UR5 with fixed gains:
# tau = (K + gamma^-2) s, s = e' + Kp e + KI int(e), e = q_d - q; no model.
# The sampled-data limit (T = 1 ms) bounds every joint's velocity gain by 28.48 N m s/rad:
# 0.9 x 2 lambda_min(M) / T, lambda_min(M) = 0.0158 kg m^2 (the wrist) over the workspace.
# Pair with plant_sim_ros/config/ur5.yaml (at rest at the path's start) and
# trajectory_ros/config/ur5_fourier.yaml (Fourier excitation path, one period: 13.3 s).
# Measured in process over the path (13.3 s): RMS |q - q_d| 3.2e-04 rad, last 20 % 9.1e-05 rad,
# largest |q_i - q_d,i| 3.8e-03 rad (adaptive_control_ros/test/test_arm_laws.py runs the first 3 s).
/**:
  ros__parameters:
    controller: pid
    model: ur5
    K: [24.0]                                   # K + gamma^-2 = 28 N m s/rad, within the limit
    # Kp [1/s]: position gain (K + 4) Kp = 28000 N m/rad on shoulder and elbow, lower on the
    # wrist (M_ii 0.017-0.26 kg m^2); below the rate limit 1800 1/s
    Kp: [1000.0, 1000.0, 1000.0, 500.0, 500.0, 200.0]
    # KI = 2 Kp [1/s^2]: Kp^2 > 2 KI (Choi C2), and the PID stable on the heaviest mode: (K + 4)
    # Kp > lambda_max(M) KI, lambda_max(M) = 4.7 kg m^2
    KI: [2000.0, 2000.0, 2000.0, 1000.0, 1000.0, 400.0]
    gamma: 0.5                                  # seed: gamma^-2 = 4
    integral_limit: [1.0]                       # anti-windup clamp on int(e) [rad s]
    limit_action: refuse
