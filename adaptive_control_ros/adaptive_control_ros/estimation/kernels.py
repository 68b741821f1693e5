"""Compiled kernels (numba ``@njit(cache=True)``) of the estimators' per-step arithmetic: the gain
matrix update, its norm ||P|| and the update of a^ (the equations of ``estimators``).

Each kernel is one call over preallocated arrays; the loops are written as the equations read
and the compiler makes them fast (a Python step on numpy costs about 0.6 us per call whatever its
size; here the arithmetic of a whole step is a few thousand flops). Compiled code is cached on
disk next to this file (``__pycache__``): a fresh clone compiles once, later processes load it.

- ``||P||``: ``top_eigenvalue`` (exact by Householder and Sturm counts, and tracked from step
  to step within NORM_TOLERANCE above the exact value, in O(p^2) on most steps).
- ``gain_matrix_step``: ``P <- (P - P W^T (mu/c I + W P W^T)^-1 W P) / mu`` (the inversion lemma
  of ``P^-1 <- mu P^-1 + c W^T W``), symmetrised as ``Q + Q^T`` with ``Q`` half of it; its
  p x p product by BLAS (dgemm), its n x n factorisation by LAPACK (dpotrf, ``cholesky``).
- ``gain_matrix_update``: the rate lambda of the period (0: sls; lambda0: efls;
  lambda0 (1 - ||P|| / k0) clipped at 0: bgf; gradient: P fixed), mu = exp(-lambda T),
  c = (1 - mu) / lambda (T for lambda = 0), the step and ||P|| (tracked:
  ``top_eigenvalue.largest_eigenvalue_tracked``);
- ``prediction_update``: ``(I + U W) a+ = b``, ``U = P W^T hR``, ``b = a + U y``, solved as
  ``a+ = b - U (I + W U)^-1 W b``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cholesky import cholesky_lower
from .top_eigenvalue import largest_eigenvalue_tracked, norm_work_size
from .work_arrays import take_matrix

GRADIENT, SLS, EFLS, BGF = 0, 1, 2, 3
"""Estimator codes (``estimators.ESTIMATORS`` order)."""


def gain_matrix_work_size(n: int, p: int) -> int:
    """Length of ``gain_matrix_update``'s work array for an n x p regressor W."""
    return n * n + n * p + p * p + norm_work_size(p)


@njit(cache=True)
def cholesky_solve(S, B, X):
    """X = S^-1 B for a symmetric positive-definite S (n x n, C order, its lower triangle
    overwritten by the Cholesky factor L, S = L L^T: ``cholesky.cholesky_lower``) and B
    (n x m). Returns False when S is not positive definite. The substitutions run over the m
    columns in the innermost loop (independent sums, each in the order of the textbook loop:
    x_i = (b_i - sum_k<i L_ik x_k) / L_ii)."""
    n, m = B.shape
    if not cholesky_lower(S):
        return False
    for i in range(n):  # L Z = B, then L^T X = Z
        for c in range(m):
            X[i, c] = B[i, c]
        for k in range(i):
            f = S[i, k]
            for c in range(m):
                X[i, c] -= f * X[k, c]
        for c in range(m):
            X[i, c] /= S[i, i]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            f = S[k, i]
            for c in range(m):
                X[i, c] -= f * X[k, c]
        for c in range(m):
            X[i, c] /= S[i, i]
    return True


@njit(cache=True)
def lu_solve(A, b):
    """b <- A^-1 b by Gaussian elimination with partial pivoting (A n x n, overwritten).
    Returns False when A is singular."""
    n = b.shape[0]
    for k in range(n):
        pivot = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[pivot, k]):
                pivot = i
        if A[pivot, k] == 0.0:
            return False
        if pivot != k:
            for j in range(n):
                A[k, j], A[pivot, j] = A[pivot, j], A[k, j]
            b[k], b[pivot] = b[pivot], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        v = b[i]
        for j in range(i + 1, n):
            v -= A[i, j] * b[j]
        b[i] = v / A[i, i]
    return True


@njit(cache=True)
def gain_matrix_step(P, W, PWt, mu, c, S, K, T):
    """P <- (P - P W^T (mu/c I + W P W^T)^-1 W P) / mu, given PWt = P W^T (p x n); S (n x n),
    K (n x p) and T (p x p) are work arrays. Returns False when mu/c I + W P W^T is not
    positive definite. The p x p product P W^T K (p^2 n multiply-adds, the update's largest
    part) is BLAS's dgemm (``np.dot`` into T, no allocation: 4x the compiled loops' speed at
    p = 50, n = 7); the other sums run over their index in ascending order, the loops ordered
    so that independent sums share the innermost loop."""
    n, p = W.shape
    for i in range(n):  # S = W P W^T + mu/c I
        for j in range(n):
            S[i, j] = 0.0
        for k in range(p):
            w = W[i, k]
            for j in range(n):
                S[i, j] += w * PWt[k, j]
        S[i, i] += mu / c
    if not cholesky_solve(S, PWt.T, K):  # K = S^-1 W P
        return False
    half = 0.5 / mu
    np.dot(PWt, K, T)
    for i in range(p):  # Q = (P - P W^T K) / (2 mu), then P = Q + Q^T
        for j in range(p):
            P[i, j] = half * (P[i, j] - T[i, j])
    for i in range(p):
        for j in range(i, p):
            P[i, j] = P[j, i] = P[i, j] + P[j, i]
    return True


@njit(cache=True)
def prediction_update(a, PWt, hR, W, y, U, S, Wb):
    """a <- a+ with (I + U W) a+ = a + U y, U = P W^T hR (p x n), through the n x n system
    (I + W U) x = W b: a+ = b - U x. U, S (n x n), Wb (n) are work arrays. Returns False when
    I + W U is singular."""
    n, p = W.shape
    for i in range(p):  # U = P W^T hR, a <- b = a + U y
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += PWt[i, k] * hR[k, j]
            U[i, j] = s
        for j in range(n):
            a[i] += U[i, j] * y[j]
    for i in range(n):  # S = I + W U, Wb = W b
        wb = 0.0
        for k in range(p):
            wb += W[i, k] * a[k]
        Wb[i] = wb
        for j in range(n):
            s = 0.0
            for k in range(p):
                s += W[i, k] * U[k, j]
            S[i, j] = s
        S[i, i] += 1.0
    if not lu_solve(S, Wb):
        return False
    for i in range(p):  # a+ = b - U x
        for j in range(n):
            a[i] -= U[i, j] * Wb[j]
    return True


@njit(cache=True)
def forgetting_rate(kind, forgetting, k0, norm):
    """lambda of the period: 0 (sls), lambda0 (efls), lambda0 (1 - ||P|| / k0) clipped at 0 (bgf)."""
    if kind == SLS:
        return 0.0
    if kind == EFLS:
        return forgetting
    return max(0.0, forgetting * (1.0 - norm / k0))


@njit(cache=True)
def gain_matrix_update(kind, P, W, PWt, dt, forgetting, k0, norm, norm_state, tolerance, work):
    """P at the next sample (``estimation.kernels.gain_matrix_step`` with mu = exp(-lambda T),
    c = (1 - mu) / lambda, or c = T for lambda = 0) and ||P|| (``largest_eigenvalue_tracked``
    with its ``norm_state`` and ``tolerance``, updated only when the step succeeded); ``work``
    holds ``gain_matrix_work_size(n, p)`` values. Returns (ok, ||P||, lambda)."""
    if kind == GRADIENT:
        return True, norm, 0.0
    lam = forgetting_rate(kind, forgetting, k0, norm)
    if lam > 0:
        mu = math.exp(-lam * dt)
        c = -math.expm1(-lam * dt) / lam
    else:
        mu, c = 1.0, dt
    n, p = W.shape
    S, start = take_matrix(work, 0, n, n)
    K, start = take_matrix(work, start, n, p)
    T, start = take_matrix(work, start, p, p)
    if not gain_matrix_step(P, W, PWt, mu, c, S, K, T):
        return False, norm, lam
    # ||P+|| <= ||P|| / mu (P+ = (P - P W^T S^-1 W P) / mu): the guess of the exact kernel
    return True, largest_eigenvalue_tracked(P, norm_state, mu, norm / mu, tolerance,
                                            work[start:]), lam
