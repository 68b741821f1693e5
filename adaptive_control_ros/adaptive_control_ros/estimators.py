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
``lambda0 T <= 1`` this keeps ||P|| <= k0 (||P|| grows at most by exp(lambda T) per period).
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

ESTIMATORS = ("gradient", "sls", "efls", "bgf")


def spectral_norm(P: np.ndarray) -> float:
    """||P||: the largest eigenvalue of a symmetric positive semi-definite P (LAPACK dsyev)."""
    eigenvalues, _, info = lapack.dsyev(P, compute_v=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"eigenvalues of P failed (LAPACK info {info})")
    return float(eigenvalues[-1])


def solve_pd(S: np.ndarray, B: np.ndarray) -> np.ndarray:
    """S^-1 B for a symmetric positive-definite S (LAPACK dposv, Cholesky)."""
    _, x, info = lapack.dposv(S, B)
    if info != 0:
        raise np.linalg.LinAlgError(f"matrix not positive definite (LAPACK info {info})")
    return x


class GainMatrix:
    """The estimator's P, advanced one control period at a time."""

    def __init__(self, kind: str, P0: np.ndarray, dt: float, forgetting: float = 0.0, k0: float = np.inf):
        if kind not in ESTIMATORS:
            raise ValueError(f"estimator {kind!r} is not one of {', '.join(ESTIMATORS)}")
        self.kind, self.dt = kind, dt
        self.forgetting, self.k0 = forgetting, k0
        self.P0 = np.array(P0, dtype=float)
        self.P = self.P0.copy()
        self.norm = spectral_norm(self.P)
        self.rate = 0.0  # lambda of the last period
        n_p = self.P.shape[0]
        self._PWt = np.zeros((n_p, 0))
        self._tmp = np.zeros((n_p, n_p))

    def reset(self) -> None:
        self.P[:] = self.P0
        self.norm = spectral_norm(self.P)
        self.rate = 0.0

    def step(self, W: np.ndarray) -> None:
        """P at the next sample, from P and W at this one."""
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
            mu = np.exp(-lam * self.dt)
            c = -np.expm1(-lam * self.dt) / lam
        else:
            mu, c = 1.0, self.dt
        P = self.P
        PWt = P @ W.T
        S = W @ PWt
        S.flat[:: S.shape[0] + 1] += mu / c
        K = solve_pd(S, PWt.T)  # S^-1 W P
        np.matmul(PWt, K, out=self._tmp)
        P -= self._tmp
        if mu != 1.0:
            P /= mu
        # symmetric by construction; remove rounding asymmetry
        np.add(P, P.T, out=self._tmp)
        np.multiply(self._tmp, 0.5, out=P)
        self.norm = spectral_norm(P)


def prediction_update(a: np.ndarray, P: np.ndarray, h: float, W: np.ndarray, R: np.ndarray,
                      y: np.ndarray, tracking: np.ndarray | None = None) -> np.ndarray:
    """a^ at the next sample from ``a^' = -k1 P (Y^T s + W^T R e)``, ``e = W a^ - y``
    (report eq. 3.11; eq. 3.12 without the tracking term ``Y^T s``), ``h = k1 T``.

    The prediction term is taken at the new estimate (backward Euler), which is unconditionally
    stable for any ``h P W^T R W`` (the sampled form of recursive least squares) where forward
    Euler needs ``h ||P W^T R W|| < 2``: ``(I + U W) a+ = b`` with ``U = h P W^T R`` and
    ``b = a - h P Y^T s + U y``, solved as ``a+ = b - U (I + W U)^-1 W b`` (an n x n solve).
    """
    U = h * (P @ W.T @ R)
    b = a + U @ y
    if tracking is not None:
        b -= h * (P @ tracking)
    S = W @ U
    S.flat[:: S.shape[0] + 1] += 1.0
    _, _, x, info = lapack.dgesv(S, W @ b)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular I + W U (LAPACK info {info})")
    return b - U @ x
