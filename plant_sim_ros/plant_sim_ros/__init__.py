"""MuJoCo plants of the seeds (3-DOF arm, TR-robot, rigid and flexible XY-table) and their node."""
