# Nicosia & Tomei 1993 (seed 001), Theorem 2: self-tuning set-point regulator,
# u = -l1^ z (1 + q'^T q') + theta^, z = q' + K (q - q_d), theta^' = -Gamma z,
# l1^' = (1 + q'^T q') |z|^2. Pair with trajectory_ros/config/arm_setpoint.yaml
# (q_d = pi/10 each) and plant_sim_ros/config/arm3.yaml (q = 0 at rest).
# The seed's data; joint 1 feels no gravity and its theta^ is held at 0 (rate 0). With
# Theorem 2's unit rate theta^ converges with a time constant of about l1^ / Gamma = 200 s:
# |q - q_d| < 1e-4 rad only after 1959 s (docs/pid_family.md); estimate_rate: [0, 200, 200]
# gets there in 8.2 s.
/**:
  ros__parameters:
    controller: self_tuning
    model: arm3
    K: [5.0, 5.0, 5.0]                   # seed: k = 5
    l1_initial: 200.0                    # seed: l1^(0) = 200
    theta_initial: [0.0, -250.0, -50.0]  # seed: theta^(0)
    estimate_rate: [0.0, 1.0, 1.0]       # Theorem 2: 1; joint 1 held
    l1_max: 220.0                        # l1_max (1 + speed_bound^2) within the 1 ms limit
    speed_bound: 2.0
    limit_action: refuse
