"""Watching runs: live view over Foxglove, rendering, terminal status and topic tools."""
