"""Reference trajectories of the seeds with analytic derivatives, and the node that publishes
them in sim time, one reference per joint-state stamp."""
