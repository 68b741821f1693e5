"""Gain matrices P of the prediction-error estimators (report section 2.3) and the update of a^.

Continuous laws (report eq. 2.16-2.21, numbered as in docs/references.md), W the filtered
regressor:
- ``gradient``: P = P0 (eq. 2.16);
- ``sls``: P' = -P W^T W P (eq. 2.17);
- ``efls``: P' = lambda P - P W^T W P, lambda constant (eq. 2.19);
- ``bgf``: the same with lambda(t) = lambda0 (1 - ||P|| / k0) (eq. 2.20, 2.21).

Sampled at the period T with W held over it, ``P^-1`` obeys a linear equation solved exactly:
``P^-1 <- mu P^-1 + c W^T W`` with ``mu = exp(-lambda T)``, ``c = (1 - mu)/lambda`` (``c = T`` for
lambda = 0). In P, by the matrix inversion lemma (an n x n solve):
``P <- (P - P W^T (mu/c I + W P W^T)^-1 W P) / mu``: P stays symmetric positive definite. For
BGF, lambda is taken from ||P|| at the start of the period and clipped at 0; with
``lambda0 T <= 1`` this keeps ||P|| <= k0 (over a period ||P|| grows at most by exp(lambda T),
and x exp(lambda0 T (1 - x)) <= 1 for x = ||P||/k0 <= 1 when lambda0 T <= 1).

Each step is one compiled kernel (``kernels``: the gain matrix update with ||P||, tracked from
step to step within ``NORM_TOLERANCE`` = 1e-13 (relative) above the exact value, never below it
(``top_eigenvalue``); the update of a^ by its n x n solve); the laws' step kernels call the same
ones.
"""
from __future__ import annotations

import math
import numpy as np

from . import kernels, top_eigenvalue

ESTIMATORS = ("gradient", "sls", "efls", "bgf")
"""Estimator names; their index is the kernels' code (kernels.GRADIENT ... kernels.BGF)."""


def spectral_norm(P: np.ndarray) -> float:
    """||P||: the largest eigenvalue of a symmetric P (``top_eigenvalue.largest_eigenvalue``)."""
    P = np.ascontiguousarray(P, dtype=float)
    work = np.empty(top_eigenvalue.eigen_work_size(P.shape[0]))
    return float(top_eigenvalue.largest_eigenvalue(P, work))


class GainMatrix:
    """The estimator's P, advanced one control period at a time (``kernels.gain_matrix_update``);
    ``code`` is the estimator's index in ESTIMATORS, ``rate`` the lambda of the last period,
    ``norm`` ||P|| within ``norm_tolerance`` above it (0: exact on every step), ``norm_state``
    its tracking state (``top_eigenvalue.largest_eigenvalue_tracked``)."""

    def __init__(self, kind: str, P0: np.ndarray, dt: float, forgetting: float = 0.0,
                 k0: float = math.inf):
        self.kind, self.dt = kind, dt
        self.forgetting, self.k0 = forgetting, k0
        self.P0 = np.array(P0, dtype=float)
        self.P = self.P0.copy()
        self.norm = spectral_norm(self.P)
        self.norm_state = top_eigenvalue.initial_norm_state(self.P)
        self.norm_tolerance = top_eigenvalue.NORM_TOLERANCE
        self.rate = 0.0
        self._work = np.empty(0)  # the update's work array, sized by the first W

    @property
    def kind(self) -> str:
        return ESTIMATORS[self.code]

    @kind.setter
    def kind(self, kind: str) -> None:
        if kind not in ESTIMATORS:
            raise ValueError(f"estimator {kind!r} is not one of {', '.join(ESTIMATORS)}")
        self.code = ESTIMATORS.index(kind)

    def reset(self) -> None:
        self.P[:] = self.P0
        self.norm = spectral_norm(self.P)
        self.norm_state[:] = top_eigenvalue.initial_norm_state(self.P)
        self.rate = 0.0

    def step(self, W: np.ndarray, PWt: np.ndarray) -> None:
        """P at the next sample from P, W at this one and ``PWt = P W^T``; P is kept when
        ``mu/c I + W P W^T`` is not positive definite (LinAlgError)."""
        size = kernels.gain_matrix_work_size(*W.shape)
        if self._work.size != size:
            self._work = np.empty(size)
        ok, norm, rate = kernels.gain_matrix_update(self.code, self.P, W, PWt, self.dt,
                                                    self.forgetting, self.k0, self.norm,
                                                    self.norm_state, self.norm_tolerance,
                                                    self._work)
        if not ok:
            raise np.linalg.LinAlgError("mu/c I + W P W^T not positive definite")
        self.norm, self.rate = norm, rate


class PredictionUpdate:
    """a^ at the next sample from ``a^' = -k1 P (Y^T s + W^T R e)``, ``e = W a^ - y``
    (report eq. 3.11; eq. 3.12 without the tracking term), for n joints and p parameters.

    The prediction term is taken at the new estimate (backward Euler), which is stable for any
    ``k1 T P W^T R W`` (the sampled form of recursive least squares), where forward Euler needs
    ``k1 T ||P W^T R W|| < 2``: ``(I + U W) a+ = b`` with ``U = P W^T hR``, ``hR = k1 T R`` and
    ``b = a + U y``, solved as ``a+ = b - U (I + W U)^-1 W b`` (an n x n solve) on work
    buffers. The composite law subtracts its drift ``k1 T P Y^T s`` from a^ before the call.
    ``a`` is written before the solve, which can fail (LinAlgError): the law's step restores
    its state then (``IndirectLaw.compute`` is transactional).
    """

    def __init__(self, n: int, p: int):
        self._U, self._S, self._Wb = np.zeros((p, n)), np.zeros((n, n)), np.zeros(n)

    def __call__(self, a: np.ndarray, PWt: np.ndarray, hR: np.ndarray, W: np.ndarray,
                 y: np.ndarray) -> None:
        """a <- a+ in place, given ``PWt = P W^T`` (``kernels.prediction_update``)."""
        if not kernels.prediction_update(a, PWt, hR, W, y, self._U, self._S, self._Wb):
            raise np.linalg.LinAlgError("I + W U singular")
