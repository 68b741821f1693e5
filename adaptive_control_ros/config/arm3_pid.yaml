# Inverse-optimal PID (Choi et al. 2003 eq. 4, seed 000) with fixed gains:
# tau = (K + gamma^-2) s, s = e' + Kp e + KI int(e), e = q_d - q.
# K is not the seed's K^(0) = 0.1, which is unstable on arm3 (K + 4 is below
# lambda_max(M) KI / Kp = 29 N m s/rad): it is the K^ the auto-tuner reaches on the six-line
# path (arm3_autotuning_pid.yaml, 1 ms), which then tracks as well (|e_i| <= 0.0152 rad).
/**:
  ros__parameters:
    controller: pid
    model: arm3
    K: [157.0, 297.0, 55.0]
    Kp: [20.0, 20.0, 20.0]
    KI: [100.0, 100.0, 100.0]
    gamma: 0.5
    integral_limit: [1.0, 1.0, 1.0]
    limit_action: refuse
