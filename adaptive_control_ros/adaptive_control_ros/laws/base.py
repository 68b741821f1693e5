"""The interface every control law of the controller node implements (one contract for every
family; a family's behaviour comes from overriding, never from testing attributes).

A law is plain Python (no rclpy). Its gains are a frozen dataclass whose fields, made with
``gain_field``, become the node's parameters: each field's ``metadata`` holds ``description``
and optionally ``low``, ``high`` (per element), ``length`` (``"joints"``, ``"parameters"`` or an
int: one value per element or one for all, see ``msgs_schema.values.per_joint``),
``choices`` and ``read_only``; the dataclass's ``validate()`` raises ``ValueError`` with the
reason for a refused combination (e.g. ``Kp^2 > 2 KI``). The controller node declares one
parameter per field, refuses what ``validate_gains`` refuses and calls ``set_gains`` with
accepted values before the next step.

Sign convention: ``compute`` returns the effort tau sent to the actuators, positive along each
joint's axis in the MJCF, so that ``M(q) q'' + C(q, q') q' + g(q) = tau``. Each law documents
how its seed's u or tau maps onto this.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import field
from typing import Any, Optional

import numpy as np


def gain_field(default: Any, description: str, *, low: Optional[float] = None,
               high: Optional[float] = None, length=None, choices=None,
               read_only: bool = False):
    """A gains dataclass field: its default and the metadata the node turns into a parameter."""
    meta: dict[str, Any] = {"description": description}
    for key, value in (("low", low), ("high", high), ("length", length), ("choices", choices)):
        if value is not None:
            meta[key] = value
    if read_only:
        meta["read_only"] = True
    return field(default=default, metadata=meta)


class ControlLaw(ABC):
    """One control law for ``n`` joints at a fixed control period ``dt``.

    Telemetry read after each ``compute`` (published on /controller/state):
    ``sliding_variable`` (n), ``parameter_estimate`` (p, maybe 0), ``gain`` (g, maybe 0),
    ``gain_matrix_norm`` (float or None), ``prediction_error`` (n or None).

    ``has_estimator``: the law's equation takes the applied effort (the prediction-error
    estimators' filtered torque); no other law reads ``applied_effort``, so they run on joint
    states without an effort field. ``tunes_gains``: the law tunes a gain online (Choi's K^,
    Nicosia-Tomei's l1^) and ``reset_gains`` puts it back. ``effort_limit``: the largest |effort|
    per joint the actuators apply (``set_effort_limit``; +inf: none), what a law with an
    integral conditions it on.

    ``compute`` is transactional: when it raises (ValueError, LinAlgError: a solve that failed)
    the law's state is what it was before the call.
    """

    name: str = ""
    has_estimator: bool = False
    tunes_gains: bool = False

    def __init__(self, n: int, dt: float):
        self.n = n
        self.dt = dt
        self.effort = np.zeros(n)
        self.sliding_variable = np.zeros(n)
        self.parameter_estimate = np.zeros(0)
        self.gain = np.zeros(0)
        self.gain_matrix_norm: float | None = None
        self.prediction_error: np.ndarray | None = None
        self.effort_limit = np.full(n, np.inf)
        self.warning: str | None = None
        self._gains = None

    @property
    def gains(self):
        """The gains in use (the last accepted by ``set_gains``)."""
        return self._gains

    @abstractmethod
    def compute(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_d: np.ndarray,
        dq_d: np.ndarray,
        ddq_d: np.ndarray,
        applied_effort: Optional[np.ndarray],
    ) -> np.ndarray:
        """Effort for this sample (a view of ``self.effort``); advances the law's state by dt.
        ``applied_effort`` (the effort held over the last period) is read only by laws with
        ``has_estimator``; the others take None."""

    @classmethod
    def validate_gains(cls, gains, model, dt: float) -> str | None:
        """Raise ValueError with the reason when ``gains`` are unacceptable for ``model`` (a
        ``RobotModel``) at period ``dt``: wrong lengths, ranges, seed conditions, or beyond the
        law's sampled-data stability limit (``sampled_data``). Return a warning (gains accepted
        but clamped to the limit) or None."""
        gains.validate()
        return None

    @abstractmethod
    def set_gains(self, gains) -> None:
        """Take new (validated) gains from the next ``compute`` on; adaptive state is kept."""

    @abstractmethod
    def reset(self) -> None:
        """Back to the initial estimates and gains."""

    def reset_gains(self) -> None:
        """Tuned gains back to their initial values, the rest of the state kept (laws with
        ``tunes_gains`` override it; the others tune nothing)."""

    def set_effort_limit(self, limit) -> None:
        """The actuators' effort limit per joint (n values, > 0, +inf for none)."""
        limit = np.array(limit, dtype=float).reshape(-1)
        if limit.shape != (self.n,) or np.any(np.isnan(limit)) or np.any(limit <= 0):
            raise ValueError(f"effort_limit: {limit.tolist()}: {self.n} positive values expected")
        self.effort_limit = limit
