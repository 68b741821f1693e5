"""Control laws: the ControlLaw base, the adaptive computed-torque family and the PID family."""
