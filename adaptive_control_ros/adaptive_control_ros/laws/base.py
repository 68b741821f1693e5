"""The interface every control law of the controller node implements.

A law is plain Python (no rclpy). Its gains are a dataclass whose fields become the node's
parameters: each field's ``metadata`` holds ``description`` and optionally ``low``, ``high``
(per element) and ``length`` (``"joints"``, ``"parameters"`` or an int) for arrays; the
dataclass's ``validate()`` raises ``ValueError`` with the reason for a refused combination
(e.g. ``Kp^2 > 2 KI``). The controller node declares one parameter per field, refuses what
``validate`` refuses and calls ``set_gains`` with accepted values before the next step.

Sign convention: ``compute`` returns the effort tau sent to the actuators, positive along each
joint's axis in the MJCF, so that ``M(q) q'' + C(q, q') q' + g(q) = tau``. Each law documents
how its seed's u or tau maps onto this.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import fields

import numpy as np


class ControlLaw(ABC):
    """One control law for ``n`` joints at a fixed control period ``dt``.

    Telemetry read after each ``compute`` (published on /controller/state):
    ``sliding_variable`` (n), ``parameter_estimate`` (p, maybe 0), ``gain`` (g, maybe 0),
    ``gain_matrix_norm`` (float or None), ``prediction_error`` (n or None).
    """

    name: str = ""
    has_estimator: bool = False

    def __init__(self, n: int, dt: float):
        self.n = n
        self.dt = dt
        self.effort = np.zeros(n)
        self.sliding_variable = np.zeros(n)
        self.parameter_estimate = np.zeros(0)
        self.gain = np.zeros(0)
        self.gain_matrix_norm: float | None = None
        self.prediction_error: np.ndarray | None = None

    @abstractmethod
    def compute(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_d: np.ndarray,
        dq_d: np.ndarray,
        ddq_d: np.ndarray,
        applied_effort: np.ndarray,
    ) -> np.ndarray:
        """Effort for this sample (a view of ``self.effort``); advances the law's state by dt."""

    @classmethod
    def validate_gains(cls, gains, model, dt: float) -> None:
        """Raise ValueError with the reason when ``gains`` are unacceptable for ``model`` (a
        ``RobotModel``) at period ``dt``: wrong lengths, ranges, seed conditions, or beyond the
        law's sampled-data stability limit."""
        gains.validate()

    @abstractmethod
    def set_gains(self, gains) -> None:
        """Take new (validated) gains from the next ``compute`` on; adaptive state is kept."""

    @abstractmethod
    def reset(self) -> None:
        """Back to the initial estimates and gains."""


def gain_fields(gains_type) -> list:
    """The dataclass fields of a gains type, each one a node parameter."""
    return list(fields(gains_type))
