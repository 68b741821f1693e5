"""The robot model read from the MJCF (Pinocchio) and the regressor built on it."""
