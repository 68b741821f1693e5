"""Gain matrices P of the prediction-error estimators (report section 2.3) and the update of a^.

Continuous laws (report eq. 2.16-2.21), W the filtered regressor:
- ``gradient``: P = P0;
- ``sls``: P' = -P W^T W P;
- ``efls``: P' = lambda P - P W^T W P, lambda constant;
- ``bgf``: the same with lambda(t) = lambda0 (1 - ||P|| / k0).

Sampled at the period T with W held over it, ``P^-1`` obeys a linear equation solved exactly:
``P^-1 <- mu P^-1 + c W^T W`` with ``mu = exp(-lambda T)``, ``c = (1 - mu)/lambda`` (``c = T`` for
lambda = 0). In P, by the matrix inversion lemma (an n x n solve):
``P <- (P - P W^T (mu/c I + W P W^T)^-1 W P) / mu``: P stays symmetric positive definite. For
BGF, lambda is taken from ||P|| at the start of the period and clipped at 0; with
``lambda0 T <= 1`` this keeps ||P|| <= k0 (over a period ||P|| grows at most by exp(lambda T),
and x exp(lambda0 T (1 - x)) <= 1 for x = ||P||/k0 <= 1 when lambda0 T <= 1).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from scipy.linalg import lapack

ESTIMATORS = ("gradient", "sls", "efls", "bgf")


def spectral_norm(P: np.ndarray) -> float:
    """||P||: the largest eigenvalue of a symmetric positive semi-definite P (LAPACK dsyev)."""
    eigenvalues, _, info = lapack.dsyev(P, compute_v=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"eigenvalues of P failed (LAPACK info {info})")
    return float(eigenvalues[-1])


class GainMatrix:
    """The estimator's P, advanced one control period at a time."""

    def __init__(self, kind: str, P0: np.ndarray, dt: float, forgetting: float = 0.0,
                 k0: float = math.inf):
        if kind not in ESTIMATORS:
            raise ValueError(f"estimator {kind!r} is not one of {', '.join(ESTIMATORS)}")
        self.kind, self.dt = kind, dt
        self.forgetting, self.k0 = forgetting, k0
        self.P0 = np.array(P0, dtype=float)
        self.P = self.P0.copy()
        self.norm = spectral_norm(self.P)
        self.rate = 0.0  # lambda of the last period
        self._tmp = np.zeros_like(self.P)
        self._S = self._S_diagonal = None  # n x n work matrix, allocated for the n of W

    def reset(self) -> None:
        self.P[:] = self.P0
        self.norm = spectral_norm(self.P)
        self.rate = 0.0

    def step(self, W: np.ndarray, PWt: np.ndarray) -> None:
        """P at the next sample from P, W at this one and ``PWt = P W^T``."""
        if self.kind == "gradient":
            return
        if self.kind == "sls":
            lam = 0.0
        elif self.kind == "efls":
            lam = self.forgetting
        else:
            lam = max(0.0, self.forgetting * (1.0 - self.norm / self.k0))
        self.rate = lam
        if lam > 0:
            mu = math.exp(-lam * self.dt)
            c = -math.expm1(-lam * self.dt) / lam
        else:
            mu, c = 1.0, self.dt
        n = W.shape[0]
        if self._S is None or self._S.shape[0] != n:
            self._S = np.zeros((n, n))
            self._S_diagonal = self._S.reshape(-1)[::n + 1]
        S = self._S
        np.matmul(W, PWt, out=S)
        self._S_diagonal += mu / c
        _, K, info = lapack.dposv(S, PWt.T)  # S^-1 W P
        if info != 0:
            raise np.linalg.LinAlgError(f"mu/c I + W P W^T not positive definite (LAPACK info {info})")
        P, tmp = self.P, self._tmp
        np.matmul(PWt, K, out=tmp)
        P -= tmp
        # symmetric by construction: remove the rounding asymmetry, and divide by mu
        np.add(P, P.T, out=tmp)
        np.multiply(tmp, 0.5 / mu, out=P)
        self.norm = spectral_norm(P)


def prediction_update(a: np.ndarray, PWt: np.ndarray, hR: np.ndarray, W: np.ndarray,
                      y: np.ndarray, drift: Optional[np.ndarray] = None) -> np.ndarray:
    """a^ at the next sample from ``a^' = -k1 P (Y^T s + W^T R e)``, ``e = W a^ - y``
    (report eq. 3.11; eq. 3.12 without the tracking term), given ``PWt = P W^T``,
    ``hR = k1 T R`` and ``drift = k1 T P Y^T s`` (None for indirect adaptation).

    The prediction term is taken at the new estimate (backward Euler), which is stable for any
    ``k1 T P W^T R W`` (the sampled form of recursive least squares), where forward Euler needs
    ``k1 T ||P W^T R W|| < 2``: ``(I + U W) a+ = b`` with ``U = P W^T hR`` and
    ``b = a - drift + U y``, solved as ``a+ = b - U (I + W U)^-1 W b`` (an n x n solve).
    """
    U = PWt @ hR
    b = U @ y
    b += a
    if drift is not None:
        b -= drift
    S = W @ U
    S.reshape(-1)[::S.shape[0] + 1] += 1.0
    _, _, x, info = lapack.dgesv(S, W @ b)
    if info != 0:
        raise np.linalg.LinAlgError(f"I + W U singular (LAPACK info {info})")
    b -= U @ x
    return b
