"""One controller step of a law, as the controller node takes it (plain Python, no rclpy).

``LawStepper`` applies gains accepted since the last step, computes the effort and refuses a
result that is not finite. A step that fails (a refused set, a failed solve: the law's
``compute`` is transactional, so its state is as before the step, or a non-finite effort) gives
no command; it is counted in ``failed`` and its reason kept in ``last_failure`` for the node to
log.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np


class LawStepper:
    """Steps ``law``; ``pending`` (set by the node on an accepted parameter change) is a
    callable that applies the new values to the law before the next step."""

    def __init__(self, law):
        self.law = law
        self.steps = self.failed = 0
        self.last_failure: Optional[str] = None
        self.pending: Optional[Callable[[object], None]] = None

    def __call__(self, q, dq, q_d, dq_d, ddq_d, applied_effort) -> Optional[np.ndarray]:
        """The effort of this step, or None (then ``last_failure`` says why)."""
        law = self.law
        try:
            if self.pending is not None:
                apply, self.pending = self.pending, None
                apply(law)
            u = law.compute(q, dq, q_d, dq_d, ddq_d, applied_effort)
        except (ValueError, np.linalg.LinAlgError) as err:
            return self._fail(f"{type(err).__name__}: {err}")
        if not np.all(np.isfinite(u)):
            return self._fail(f"the law gave {u.tolist()}")
        self.steps += 1
        return u

    def _fail(self, reason: str) -> None:
        self.failed += 1
        self.last_failure = reason
        return None
