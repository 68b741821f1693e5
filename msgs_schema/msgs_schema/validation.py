"""Checks every node applies to the joint states it receives, and the counter of what it drops.

A value is accepted when it is finite and ``|x| <= MAX_ABS_VALUE`` (``layouts.check_values``,
the check of every layout and command too). ``JointStateReader`` picks a node's joints out of a sensor_msgs/JointState by
name and checks lengths and values; ``DropCounter`` counts dropped messages by reason and logs
at most once per period, since a log call costs far more than the check (rclpy's logger takes
0.5-0.8 ms per call here, even when its throttle then suppresses the line).
"""
from __future__ import annotations

import time
from typing import Callable, Optional, Sequence

import numpy as np

from .layouts import MAX_ABS_VALUE, SchemaError, check_values

DROP_REPORT_S = 2.0
"""Wall seconds between two reports of a DropCounter (nodes flush theirs on a timer this often)."""


class JointStateReader:
    """Positions, velocities and efforts of ``joints`` out of a JointState, by name.

    ``need``: the fields that must hold one value per name (of "position", "velocity",
    "effort"); an ``optional`` field may also be empty (then read as zeros). ``read`` fills
    pre-allocated arrays (one per field, in ``joints`` order) and returns them, or raises
    SchemaError with the reason; the name index is computed again only when the names change.
    """

    FIELDS = ("position", "velocity", "effort")

    def __init__(self, joints: Sequence[str], need: Sequence[str], optional: Sequence[str] = ()):
        unknown = set(need) | set(optional)
        if not unknown <= set(self.FIELDS):
            raise ValueError(f"fields {sorted(unknown - set(self.FIELDS))} are not JointState's")
        self.joints = list(joints)
        self.values = {f: np.zeros(len(self.joints)) for f in self.FIELDS
                       if f in need or f in optional}
        self._fields = [(f, f in optional, self.values[f]) for f in self.values]
        self._names: Optional[list[str]] = None
        self._index: list[int] = []
        self._identity = False

    def _index_of(self, names: list[str]) -> None:
        missing = [j for j in self.joints if j not in names]
        if missing:
            self._names = None
            raise SchemaError(f"its joints {list(names)} lack {missing}")
        if len(set(names)) != len(names):
            self._names = None
            raise SchemaError(f"its joint names {list(names)} repeat")
        self._index = [names.index(j) for j in self.joints]
        self._identity = self._index == list(range(len(names)))
        self._names = list(names)

    def read(self, msg) -> dict[str, np.ndarray]:
        names = msg.name
        if names != self._names:
            self._index_of(names)
        m = len(names)
        for field, optional, out in self._fields:
            raw = getattr(msg, field)
            if len(raw) == m:
                # plain Python on the few values (see layouts.SMALL): a numpy call costs more
                picked = raw if self._identity else [raw[i] for i in self._index]
                if not all(-MAX_ABS_VALUE <= x <= MAX_ABS_VALUE for x in picked):
                    check_values(np.asarray(picked, dtype=float), field)  # raises, with the value
                out[:] = picked
            elif optional and len(raw) == 0:
                out[:] = 0.0
            else:
                raise SchemaError(f"{field} has {len(raw)} values for {m} names")
        return self.values


class DropCounter:
    """Counts dropped messages by reason; logs the first at once, then at most one summary per
    ``period`` seconds (wall time): ``N <what> dropped (k since the last report): n x why; ...``
    with the ``REPORTED_REASONS`` most frequent reasons since the last report, and what
    ``context()`` says when given (for example what was received meanwhile)."""

    REPORTED_REASONS = 5
    KEPT_REASONS = 64
    """Distinct reasons kept between two reports; further ones are counted together."""

    def __init__(self, log: Callable[[str], None], what: str, period: float = DROP_REPORT_S,
                 clock: Callable[[], float] = time.monotonic,
                 context: Optional[Callable[[], str]] = None):
        self.count = 0
        self._log, self._what, self._period, self._clock = log, what, period, clock
        self._context = context
        self._reported = 0
        self._next_report = -np.inf
        self._reasons: dict[str, int] = {}

    def drop(self, reason: str) -> None:
        self.count += 1
        reasons = self._reasons
        if reason not in reasons and len(reasons) >= self.KEPT_REASONS:
            reason = f"reasons beyond the first {self.KEPT_REASONS}"
        reasons[reason] = reasons.get(reason, 0) + 1
        now = self._clock()
        if now >= self._next_report:
            self._report(now)

    def _report(self, now: float) -> None:
        ranked = sorted(self._reasons.items(), key=lambda item: -item[1])
        shown = "; ".join(f"{n} x {why}" for why, n in ranked[:self.REPORTED_REASONS])
        rest = sum(n for _, n in ranked[self.REPORTED_REASONS:])
        if rest:
            shown += f"; {rest} x {len(ranked) - self.REPORTED_REASONS} other reasons"
        context = "" if self._context is None else f" ({self._context()})"
        self._log(f"{self.count} {self._what} dropped ({self.count - self._reported} since the "
                  f"last report): {shown}{context}")
        self._reported = self.count
        self._reasons.clear()
        self._next_report = now + self._period

    def flush(self) -> None:
        """Log the drops not reported yet (nodes call it on a timer of ``DROP_REPORT_S``)."""
        if self.count > self._reported:
            self._report(self._clock())
