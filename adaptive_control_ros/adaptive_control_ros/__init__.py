"""Adaptive, auto-tuning PID, robust and self-tuning controllers of the seeds, their observer,
bag recorder and analysis."""
