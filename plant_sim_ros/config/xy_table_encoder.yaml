# Rigid XY-table as in the report's experiments: 5 ms sample time, encoder positions only with
# the measurement variance 3.5e-11 m^2 (x) and 8.4e-11 m^2 (y) in end-effector units, i.e. a
# standard deviation sqrt(var) / r in wheel radians (r = 0.01 m), and a quantum of 2 pi / 4000
# rad (the report gives none: a 1000-line encoder read in quadrature, as docs/observer.md).
plant:
  ros__parameters:
    model: xy_table
    control_period: 0.005
    physics_dt: 0.001
    initial_position: [25.0, 50.0]
    position_noise_std: [5.916079783099616e-04, 9.16515138991168e-04]
    encoder_resolution: [1.5707963267948966e-03, 1.5707963267948966e-03]
    publish_velocity: false
