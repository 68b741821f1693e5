# Direct, indirect and composite adaptive control of the TR-robot (report gains) on the circle
# with viscous damping b on phi, unknown to the controllers, b in [0, 200] N m s/rad (9 values),
# and a constant payload mass of 1, 2 or 3 kg (the controllers' initial estimate is the
# report's a^(0) = [3, 2, 2]). Late error: max |e_j| over [4, 6] s; where does it pass 1 mm?
name: tr_damping_robustness
plant:
  file: plant_sim_ros/config/tr_robot.yaml
  set:
    joint_damping: [0.0, 0.0]
    mass_schedule_body: payload
    mass_schedule: [2.0, 0.0, 0.0]   # m(t) = mean: a constant payload mass
reference: {file: trajectory_ros/config/tr_circle.yaml}
duration: 6.0
metric:
  window: [4.0, 6.0]
  weights: {max_position_error: 1.0}
  settling_threshold: 1.0e-3
  diverged_above: 1.0
sweep:
  laws:
    - {name: direct, file: adaptive_control_ros/config/tr_direct.yaml}
    - {name: indirect, file: adaptive_control_ros/config/tr_indirect.yaml}
    - {name: composite, file: adaptive_control_ros/config/tr_composite.yaml}
  grid:
    "joint_damping[1]": [0.0, 2.0, 5.0, 10.0, 25.0, 50.0, 100.0, 150.0, 200.0]
    "mass_schedule[0]": [1.0, 2.0, 3.0]
