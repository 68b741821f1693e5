# Nicosia & Tomei 1993 (seed 001), Theorem 1 / eq. (29): robust tracking with disturbance
# attenuation, u = -[k0 + k1 (q'^T q' + q_d'^T q_d')] e2, e2 = (q' - q_d') + k (q - q_d).
# Pair with trajectory_ros/config/arm_trapezoid_line.yaml (line, peak 1.5 m/s) and
# plant_sim_ros/config/arm3_line.yaml (start of the line).
# Seed runs: k0 = 10, k = 1000 ("lo00"), k1 = 0, 100, 1000. At 1 ms on arm3 the sampled-data
# limit (k0 + 2 k1 speed_bound^2 <= 1107 N m s/rad) admits k1 <= 60 with speed_bound = 3 rad/s;
# k1 = 100 and 1000 need a period of 50 us in-process, or limit_action: clamp.
/**:
  ros__parameters:
    controller: robust
    model: arm3
    k0: 10.0
    k: 1000.0
    k1: 50.0
    speed_bound: 3.0
    limit_action: refuse
