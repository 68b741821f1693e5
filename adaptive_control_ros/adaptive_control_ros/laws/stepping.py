"""One controller step of a law, as the controller node takes it (plain Python, no rclpy).

``LawStepper`` applies gains accepted since the last step, computes the effort and refuses a
result that is not finite. A step that fails (a refused set, a failed solve, a non-finite
effort) gives no command and leaves the law exactly as it was before the step: every array
and value of the law, its filter and its gain matrix is saved before ``compute`` into copies
allocated once (``LawSnapshot``) and put back when the step fails. The failure is counted in
``failed`` and its reason kept in ``last_failure`` for the node to log.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

PARTS = ("filter", "gain_matrix")
"""The objects a law steps besides itself (``IndirectLaw``, ``CompositeLaw``)."""


class LawSnapshot:
    """Every array and value of ``law`` (and of its ``PARTS``), saved by ``save`` into copies
    allocated by ``layout`` and put back by ``restore``. ``layout`` runs again after anything
    that may replace an array or add an attribute (``set_gains`` builds some arrays anew):
    the stepper calls it after applying new gains; ``restore`` refuses a stale layout.

    Cost: one slice assignment per array and one ``getattr`` per value, a quarter to a third of
    the law's own step (composite law on the TR-robot, 25 arrays and 24 values: 6 us beside a
    22 us step at load average 1 on 2 cores, 15 us beside 46 us at load 30); the controller
    node's cycle is ten times that, and the in-process runner steps the law without it."""

    def __init__(self, law):
        self.parts = [law] + [getattr(law, name) for name in PARTS
                              if getattr(law, name, None) is not None]
        self.layout()

    def layout(self) -> None:
        self.arrays = [(part, key, value, np.empty_like(value)) for part in self.parts
                       for key, value in vars(part).items() if isinstance(value, np.ndarray)]
        self.values = [(part, key) for part in self.parts for key, value in vars(part).items()
                       if not isinstance(value, np.ndarray)]
        self.saved = [None] * len(self.values)

    def save(self) -> None:
        for _, _, array, copy in self.arrays:
            copy[...] = array
        saved = self.saved
        for i, (part, key) in enumerate(self.values):
            saved[i] = getattr(part, key)

    def restore(self) -> None:
        stale = [key for part, key, array, _ in self.arrays if vars(part).get(key) is not array]
        added = sum(len(vars(part)) for part in self.parts) != len(self.arrays) + len(self.values)
        if stale or added:
            raise RuntimeError(f"law snapshot out of date (replaced: {stale}): layout() was not "
                               "called after the law changed its attributes")
        for _, _, array, copy in self.arrays:
            array[...] = copy
        for (part, key), value in zip(self.values, self.saved):
            setattr(part, key, value)


class LawStepper:
    """Steps ``law``; ``pending`` (set by the node on an accepted parameter change) is a
    callable that applies the new values to the law before the next step."""

    def __init__(self, law):
        self.law = law
        self.steps = self.failed = 0
        self.last_failure: Optional[str] = None
        self.pending: Optional[Callable[[object], None]] = None
        self._snapshot = LawSnapshot(law)

    def __call__(self, q, dq, q_d, dq_d, ddq_d, applied_effort) -> Optional[np.ndarray]:
        """The effort of this step, or None (then the law is as before the call and
        ``last_failure`` says why). Gains accepted since the last step are applied first and
        kept when the step fails."""
        law, snapshot = self.law, self._snapshot
        try:
            if self.pending is not None:
                apply, self.pending = self.pending, None
                apply(law)
                snapshot.layout()
        except ValueError as err:  # refused: the set checks before it changes anything
            return self._fail(f"{type(err).__name__}: {err}")
        snapshot.save()
        try:
            u = law.compute(q, dq, q_d, dq_d, ddq_d, applied_effort)
        except (ValueError, np.linalg.LinAlgError) as err:
            snapshot.restore()
            return self._fail(f"{type(err).__name__}: {err}")
        if not np.all(np.isfinite(u)):
            reason = f"the law gave {u.tolist()}"  # before the restore: u is the law's array
            snapshot.restore()
            return self._fail(reason)
        self.steps += 1
        return u

    def _fail(self, reason: str) -> None:
        self.failed += 1
        self.last_failure = reason
        return None
