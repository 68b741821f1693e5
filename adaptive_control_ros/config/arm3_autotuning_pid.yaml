# Choi, Oh, Oh, Chung 2003 (seed 000): auto-tuning inverse-optimal PID on the six-line path.
# tau_i = (K^_i + gamma^-2) s_i, s = e' + Kp e + KI int(e), e = q_d - q;
# K^_i' = Gamma_i s_i^2 while |s_i| > Kp_i |e_i|_t (Choi eq. 12, 13, 16, 17).
# Pair with plant_sim_ros/config/arm3_choi.yaml (start at the first way-point) and
# trajectory_ros/config/arm_lines.yaml. Measured on arm3 at 1 ms: docs/pid_family.md.
/**:
  ros__parameters:
    controller: autotuning_pid
    model: arm3
    K: [0.1, 0.1, 0.1]              # seed: K^_i(0) = 0.1
    Kp: [20.0, 20.0, 20.0]          # seed: Kp = 20 I
    KI: [100.0, 100.0, 100.0]       # seed: KI = 100 I (Kp^2 = 400 > 2 KI = 200)
    gamma: 0.5                      # seed: gamma = 0.5, so tau_i = (K^_i + 4) s_i
    target_error: [0.02, 0.02, 0.02]  # seed: |e_i|_t = 0.02 rad, |s_i|_t = Kp |e_i|_t = 0.4
    tuning_rate: [3000.0, 3000.0, 3000.0]  # Gamma_i, not legible in the seed: chosen so
                                           # that K^ rises during the first second and then
                                           # stops, as in Choi's Fig. 5
    K_max: [1000.0, 1000.0, 1000.0] # safety bound; K_max + 4 within the 1 ms limit (1107)
    integral_limit: [1.0, 1.0, 1.0] # anti-windup clamp on int(e) (rad s)
    limit_action: refuse
