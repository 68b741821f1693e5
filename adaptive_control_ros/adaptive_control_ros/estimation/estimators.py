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

Speed (the step is a sequence of small calls, each costing microseconds from Python): ||P|| by
Eigen's self-adjoint eigenvalue solver (through eigenpy, Pinocchio's binding; the same largest
eigenvalue as LAPACK dsyev to a few 1e-15 relative, in 16 us instead of 20 on 16 x 16), the
n x n Cholesky by Eigen's LLT, and products that accumulate into a buffer by BLAS dgemm/dgemv
(``y <- alpha A x + beta y`` in one call) on transposed views, so that nothing is copied.
"""
from __future__ import annotations

import math
from typing import Optional

import eigenpy
import numpy as np
from scipy.linalg import blas, lapack

ESTIMATORS = ("gradient", "sls", "efls", "bgf")
_EIGENVALUES_ONLY = eigenpy.DecompositionOptions.EigenvaluesOnly
_SUCCESS = eigenpy.ComputationInfo.Success


def spectral_norm(P: np.ndarray, solver: Optional[eigenpy.SelfAdjointEigenSolver] = None) -> float:
    """||P||: the largest eigenvalue of a symmetric positive semi-definite P (Eigen's
    SelfAdjointEigenSolver: Householder tridiagonalisation, implicit symmetric QR); ``solver``
    (one of P's size) is reused where given."""
    if solver is None:
        solver = eigenpy.SelfAdjointEigenSolver(P.shape[0])
    solver.compute(P, _EIGENVALUES_ONLY)
    if solver.info() != _SUCCESS:
        raise np.linalg.LinAlgError(f"eigenvalues of P failed ({solver.info()})")
    return float(solver.eigenvalues()[-1])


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
        self._P_transposed = self.P.T  # P in Fortran order (P is symmetric): dgemm's output
        self._eigen = eigenpy.SelfAdjointEigenSolver(self.P.shape[0])
        self.norm = spectral_norm(self.P, self._eigen)
        self.rate = 0.0  # lambda of the last period
        self._S = self._S_diagonal = self._cholesky = None  # n x n, allocated for the n of W

    def reset(self) -> None:
        self.P[:] = self.P0
        self.norm = spectral_norm(self.P, self._eigen)
        self.rate = 0.0

    def step(self, W: np.ndarray, PWt: np.ndarray) -> None:
        """P at the next sample from P, W at this one and ``PWt = P W^T`` (C order)."""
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
            self._cholesky = eigenpy.LLT(n)
        S, cholesky = self._S, self._cholesky
        np.matmul(W, PWt, out=S)
        self._S_diagonal += mu / c
        cholesky.compute(S)
        if cholesky.info() != _SUCCESS:
            raise np.linalg.LinAlgError(f"mu/c I + W P W^T not positive definite ({cholesky.info()})")
        K = cholesky.solve(PWt.T)  # S^-1 W P (n x p)
        # Q = (P - P W^T S^-1 W P) / (2 mu), then P <- Q + Q^T: symmetric by construction, the
        # sum removes the rounding asymmetry. Q^T = (P^T - PWt K) / (2 mu) by dgemm on Fortran
        # views (no copies); the sum of P and its own transpose is buffered by numpy.
        half = 0.5 / mu
        blas.dgemm(-half, PWt.T, K.T, half, self._P_transposed, trans_a=1, trans_b=1, overwrite_c=1)
        P = self.P
        np.add(P, P.T, out=P)
        self.norm = spectral_norm(P, self._eigen)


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
        self._U = np.zeros((p, n))
        self._Ut = self._U.T
        self._St = np.zeros((n, n))  # (I + W U)^T: its Fortran view is I + W U
        self._St_diagonal = self._St.reshape(-1)[::n + 1]
        self._Wb = np.zeros(n)

    def __call__(self, a: np.ndarray, PWt: np.ndarray, hR: np.ndarray, W: np.ndarray,
                 y: np.ndarray) -> None:
        """a <- a+ in place (``a`` a contiguous float64 vector), given ``PWt = P W^T``."""
        U, Ut, St = self._U, self._Ut, self._St
        np.matmul(PWt, hR, out=U)
        if blas.dgemv(1.0, Ut, y, 1.0, a, trans=1, overwrite_y=1) is not a:  # a <- b
            raise ValueError("the estimate must be a contiguous float64 vector (updated in place)")
        np.matmul(Ut, W.T, out=St)
        self._St_diagonal += 1.0
        np.matmul(W, a, out=self._Wb)
        _, _, x, info = lapack.dgesv(St.T, self._Wb, overwrite_a=1, overwrite_b=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"I + W U singular (LAPACK info {info})")
        blas.dgemv(-1.0, Ut, x, 1.0, a, trans=1, overwrite_y=1)

