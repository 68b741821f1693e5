"""Periodic deadlines on the steady clock, for a process that polls instead of sleeping.

A realtime plant with ``realtime_wait: spin`` ticks from ``DeadlineTicker.poll`` called in a
polling loop (``runtime.run_nodes``), instead of from an rclpy wall timer: a thread that sleeps
can wake late on a VM (on 2026-12-20's machine a bare Python process sleeping to absolute 2 ms
deadlines woke with p99 lateness 1.2 ms, with SCHED_FIFO too; 0.1 ms on 2026-12-23's, where the
plant's timer in a busy process still fired with p99 122-454 us of jitter); a polling loop
sees its deadline within a poll (rclpy's EventsExecutor returns from ``spin_once`` with timeout 0
in about 75 us when nothing is pending; the last stretch before a deadline is waited on the clock
alone), for some CPU: 0.55-0.61 of a core against 0.36-0.46
for the timer, composed at 500 Hz (2026-12-23).

Deadlines stay on the grid t0 + k T: a poll past several deadlines ticks once and skips the
rest (as rclpy's timers do), counting them in ``missed``.
"""
from __future__ import annotations

import math
import time
from typing import Callable


class DeadlineTicker:
    """Calls ``tick()`` once per ``period`` seconds of the steady clock when polled.

    ``poll(now)`` with ``now`` the steady clock (``time.monotonic()``): at or past the next
    deadline it ticks once, moves the deadline to the first grid point after ``now`` and counts
    the grid points it passed over in ``missed``; before it, nothing. The first deadline is one
    period after construction (or after ``start``)."""

    def __init__(self, period: float, tick: Callable[[], None], now: float | None = None):
        if not period > 0.0:
            raise ValueError(f"period must be > 0, got {period}")
        self.period, self.tick = period, tick
        self.ticks = self.missed = 0
        self.start(time.monotonic() if now is None else now)

    def start(self, now: float) -> None:
        """The grid t = now + k period, k >= 1."""
        self.deadline = now + self.period

    def poll(self, now: float) -> bool:
        """Tick if ``now`` is at or past the deadline; True if it ticked."""
        if now < self.deadline:
            return False
        late = int(math.floor((now - self.deadline) / self.period))  # grid points passed over
        self.missed += late
        self.deadline += (late + 1) * self.period
        self.ticks += 1
        self.tick()
        return True
