# Observer of the report's XY-table experiments (seed 002, section 5.2 and appendix F), in the
# joint units of plant_sim_ros' xy_table (belt-wheel angles phi1, phi3; x = rx phi1, y = ry phi3,
# rx = ry = 0.01 m). Run: observer_node --ros-args --params-file xy_observer.yaml
observer:
  ros__parameters:
    use_sim_time: true
    model: xy_table
    control_period: 0.005            # report: sample time 5 ms
    gain_method: poles               # report: gain by pole placement (Q unknown)
    filter_pole_real: [-37.27, -37.27]   # report: -37.27 +- 37.27 i, mapped by z = exp(sT)
    filter_pole_imag: [37.27, 37.27]
    # riccati: report's R_x, R_y = 3.5e-11, 8.4e-11 m^2 over rx^2 = 1e-4 m^2/rad^2, and
    # q = r |s|^4, the Kalman filter whose poles are the report's (within 0.3 %)
    measurement_variance: [3.5e-7, 8.4e-7]
    process_variance: [2.7e0, 6.48e0]
    # report's nominal a = [40, 4, 50, 15] (kg, kg, N, N at the end effector) in joint units:
    # inertia a rx^2 [kg m^2], friction f rx [N m]
    inertia: [4.0e-3, 4.0e-4]
    friction: [0.5, 0.15]
    use_measured_velocity: false
