"""Progress of a run in sim time (no rclpy): sim time, real-time factor and ETA.

The real-time factor is RTF = (s_now - s_then) / (w_now - w_then) over the samples of the last
``window`` wall seconds (sim seconds per wall second: 1 is real time, a lockstep run on a loaded
machine runs below it); ETA = (duration - s_now) / RTF wall seconds.
"""
from __future__ import annotations

from collections import deque
from typing import Optional

BAR_WIDTH = 24


class Progress:
    """(wall, sim) samples of one run of ``duration`` sim seconds."""

    def __init__(self, duration: float, window: float = 5.0):
        if duration <= 0:
            raise ValueError(f"duration must be > 0 sim seconds, got {duration}")
        self.duration = duration
        self.window = window
        self.samples: deque[tuple[float, float]] = deque()

    def add(self, wall: float, sim: float) -> None:
        self.samples.append((wall, sim))
        while len(self.samples) > 2 and wall - self.samples[1][0] >= self.window:
            self.samples.popleft()

    @property
    def sim(self) -> float:
        return self.samples[-1][1] if self.samples else 0.0

    def rtf(self) -> Optional[float]:
        """Sim seconds per wall second over the window; None before two samples."""
        if len(self.samples) < 2:
            return None
        (w0, s0), (w1, s1) = self.samples[0], self.samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else None

    def eta(self) -> Optional[float]:
        """Wall seconds left at the current RTF; None while unknown (or nothing moves)."""
        rtf = self.rtf()
        if not rtf or rtf <= 0:
            return None
        return max(0.0, self.duration - self.sim) / rtf

    def line(self, label: str = "", bar: bool = False) -> str:
        """``label  [####....]  2.310/6.000 s sim  RTF 0.42  ETA 8.8 s``; no bar: plain text."""
        fraction = min(1.0, max(0.0, self.sim / self.duration))
        rtf, eta = self.rtf(), self.eta()
        parts = [label] if label else []
        if bar:
            filled = int(round(fraction * BAR_WIDTH))
            parts.append("[" + "#" * filled + "." * (BAR_WIDTH - filled) + "]")
        parts.append(f"{self.sim:.3f}/{self.duration:.3f} s sim ({100 * fraction:.0f} %)")
        parts.append(f"RTF {rtf:.3g}" if rtf is not None else "RTF -")
        parts.append(f"ETA {eta:.1f} s" if eta is not None else "ETA -")
        return "  ".join(parts)
