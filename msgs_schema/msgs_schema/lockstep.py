"""The lockstep protocol of the controller, without ROS: states and references paired by stamp.

In lockstep the plant publishes its state with stamp t_k and waits for the one command that
answers it; the trajectory publishes the reference of t_k (and of t_k+1 ahead). The controller
answers exactly once per state stamp, once the reference of that stamp has come. ``Lockstep``
holds that logic, fed with (integer-nanosecond stamp, value) pairs in arrival order:

- pairing: a state and a reference of the same stamp make a ``Pair`` to step on; states and
  references older than a paired stamp are dropped (they can no longer be answered);
- eviction: at most ``buffered`` of each wait for their partner; when full, the earliest
  state goes (the newest matters), and the reference farthest from the latest state's stamp,
  so that a flood of references with stray stamps never evicts the one the loop waits for;
- re-announce: a state with the stamp already answered is the plant still waiting for its
  command (it resends until answered): the same command goes again, without a new step, only
  while the first answer had no matched subscriber to reach (start-up); a delivered answer
  that is merely slow is never doubled, or the plant would take the copy as the answer to its
  next state. A reference of the answered stamp is ignored;
- restart: a state stamp earlier than the last answered one means the plant was reset: the law
  restarts from its initial state, the waiting states go, and so do the references except one
  of that very stamp.

Stamps are integer nanoseconds everywhere (``time_msg_ns`` of a builtin_interfaces/Time,
``seconds_ns`` of the float seconds a layout carries, ``ns_seconds`` back), so that equal
stamps compare equal.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

BUFFERED = 16
"""States and references kept while waiting for their partner of the same stamp."""


def time_msg_ns(stamp) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time (anything with ``sec``, ``nanosec``).

    The stamp conversions of every node are these three and ``layouts.stamp_seconds`` (Time
    to float seconds); ``recording.bag_reader.seconds_array_ns`` is ``seconds_ns`` over an
    array of a bag's stamps."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def ns_seconds(stamp: int) -> float:
    """Float seconds of an integer-nanosecond stamp, as ``layouts.stamp_seconds`` converts a
    Time (``sec + nanosec 1e-9``, the same arithmetic without building a Time message), so
    that every node writes the same float for a stamp."""
    sec, nanosec = divmod(stamp, 1_000_000_000)
    return sec + nanosec * 1e-9


def seconds_ns(seconds: float) -> int:
    """Integer nanoseconds of a stamp carried as float seconds (a layout's ``stamp`` field):
    the nearest, exact for every stamp a node converted from nanoseconds (below 2^53 ns)."""
    return round(seconds * 1e9)


@dataclass(frozen=True)
class Pair:
    """A state and the reference of the same stamp: one step of the law."""

    stamp: int
    state: Any
    reference: Any


@dataclass(frozen=True)
class Decision:
    """What the controller does after one input: ``restart`` (reset the law first), ``resend``
    (publish the last command again), ``step`` (compute and answer this pair)."""

    step: Optional[Pair] = None
    resend: bool = False
    restart: bool = False


NOTHING = Decision()


class Lockstep:
    """The matcher of one controller; see the module docstring. ``evicted(reason)`` is called
    for each state or reference dropped from a full buffer."""

    def __init__(self, buffered: int = BUFFERED,
                 evicted: Callable[[str], None] = lambda reason: None):
        if buffered < 1:
            raise ValueError(f"buffered must be at least 1, got {buffered}")
        self.buffered = buffered
        self._evicted = evicted
        self.last: Optional[int] = None  # stamp of the last answer
        self.latest_state: Optional[int] = None  # stamp of the latest state
        self.delivered = False  # the last answer had a matched subscriber
        self.repeated = self.restarts = 0
        self._states: dict[int, Any] = {}
        self._references: dict[int, Any] = {}

    @property
    def waiting(self) -> tuple[int, int]:
        """(states, references) waiting for their partner."""
        return len(self._states), len(self._references)

    def state(self, stamp: int, value: Any) -> Decision:
        """A well-formed state of ``stamp`` (integer ns)."""
        self.latest_state = stamp
        restart = False
        if self.last is not None:
            if stamp == self.last:
                self.repeated += 1
                return Decision(resend=not self.delivered)
            if stamp < self.last:
                restart = True
                self.restarts += 1
                self.last = None
                self._states.clear()
                for old in [s for s in self._references if s != stamp]:
                    del self._references[old]
        self._keep(self._states, stamp, value)
        return Decision(step=self._pair(stamp), restart=restart)

    def reference(self, stamp: int, value: Any) -> Decision:
        """A well-formed reference of ``stamp`` (integer ns)."""
        if stamp == self.last:
            return NOTHING  # answered already (the reference of a re-announced state)
        self._keep(self._references, stamp, value)
        pair = self._pair(stamp)
        return NOTHING if pair is None else Decision(step=pair)

    def answered(self, stamp: int, delivered: bool) -> None:
        """The command of ``stamp`` was published (``delivered``: to a matched subscriber)."""
        self.last = stamp
        self.delivered = delivered

    def resent(self, delivered: bool) -> None:
        """The last command was published again."""
        self.delivered = delivered

    def _keep(self, buffer: dict, stamp: int, value: Any) -> None:
        buffer[stamp] = value
        if len(buffer) > self.buffered:
            anchor = self.latest_state
            if buffer is self._states or anchor is None:
                del buffer[min(buffer)]
                self._evicted(f"{self.buffered} waiting: the earliest dropped")
            else:
                del buffer[max(buffer, key=lambda s: abs(s - anchor))]
                self._evicted(f"{self.buffered} waiting: the farthest from the latest state "
                              "dropped")

    def _pair(self, stamp: int) -> Optional[Pair]:
        if stamp not in self._states or stamp not in self._references:
            return None
        if self.last is not None and stamp < self.last:
            return None
        pair = Pair(stamp, self._states.pop(stamp), self._references.pop(stamp))
        for buffer in (self._states, self._references):
            for old in [s for s in buffer if s < stamp]:
                del buffer[old]
        return pair
