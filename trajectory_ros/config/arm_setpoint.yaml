# Nicosia-Tomei 1993 (seed 001), Theorem 2: self-tuning regulation to q_d = [pi/10, pi/10, pi/10]
# (uncertain OCR reading) from q = 0 at rest.
/**:
  ros__parameters:
    trajectory: setpoint
    model: arm3
    setpoint: [0.3141592653589793, 0.3141592653589793, 0.3141592653589793]
    start_time: 0.0
    time_scale: 1.0
