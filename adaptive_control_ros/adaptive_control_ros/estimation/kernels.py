"""Compiled kernels (numba ``@njit(cache=True)``) of the estimators' per-step arithmetic: the gain
matrix update, its norm ||P|| and the update of a^ (the equations of ``estimators``).

Each kernel is one call over preallocated arrays; the loops are written as the equations read
and the compiler makes them fast (a Python step on numpy costs about 0.6 us per call whatever its
size; here the arithmetic of a whole step is a few thousand flops). Compiled code is cached on
disk next to this file (``__pycache__``): a fresh clone compiles once, later processes load it.

- ``largest_eigenvalue(P, work)``: ||P|| of a symmetric P, by Householder reduction to a
  tridiagonal T (Golub & Van Loan, Algorithm 8.3.1, on the lower triangle), then bisection on
  the Sturm count of T (the number of eigenvalues below x is the number of negative pivots of
  T - x I; eight points of the bracket at a time) down to the last bit, from the bracket of
  Laguerre's iteration on det(T - x I) started at Gershgorin's bound (``_laguerre_bracket``,
  cubic for a simple largest eigenvalue: the bisection then has a few ulps left, not the whole
  Gershgorin interval) where the Sturm counts confirm it, else from Gershgorin's bracket; in
  the gain matrix update, from the bracket the counts confirm around ||P|| / mu, the last
  step's value over the forgetting (``largest_eigenvalue_near``), before Laguerre's.
  Equal to LAPACK dsyev's largest eigenvalue to a few 1e-16 relative (2.2e-15 at most on the
  gain matrices of a composite run and random matrices; up to 9 ulps from the former full
  bisection, which was 2.0e-15 from dsyev).
- ``gain_matrix_step``: ``P <- (P - P W^T (mu/c I + W P W^T)^-1 W P) / mu`` (the inversion lemma
  of ``P^-1 <- mu P^-1 + c W^T W``), symmetrised as ``Q + Q^T`` with ``Q`` half of it; its
  p x p product by BLAS (dgemm).
- ``gain_matrix_update``: the rate lambda of the period (0: sls; lambda0: efls;
  lambda0 (1 - ||P|| / k0) clipped at 0: bgf; gradient: P fixed), mu = exp(-lambda T),
  c = (1 - mu) / lambda (T for lambda = 0), the step and ||P||;
- ``prediction_update``: ``(I + U W) a+ = b``, ``U = P W^T hR``, ``b = a + U y``, solved as
  ``a+ = b - U (I + W U)^-1 W b``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

EPSILON = np.finfo(np.float64).eps
GRADIENT, SLS, EFLS, BGF = 0, 1, 2, 3
"""Estimator codes (``estimators.ESTIMATORS`` order)."""
SECTIONS = 8
LAGUERRE_STEPS = 16


def eigen_work_size(p: int) -> int:
    """Length of ``largest_eigenvalue``'s work array for a p x p matrix."""
    return p * p + 2 * p + 3 * SECTIONS


def gain_matrix_work_size(n: int, p: int) -> int:
    """Length of ``gain_matrix_update``'s work array for an n x p regressor W."""
    return n * n + n * p + p * p + eigen_work_size(p)


@njit(cache=True)
def take_vector(work, start, size):
    """The vector work[start:start + size] and the index after it (work arrays carved out of
    one preallocated buffer: no allocation in a step)."""
    return work[start:start + size], start + size


@njit(cache=True)
def take_matrix(work, start, rows, cols):
    """The rows x cols matrix laid out in work[start:] and the index after it."""
    stop = start + rows * cols
    return work[start:stop].reshape((rows, cols)), stop


@njit(cache=True)
def cholesky_solve(S, B, X):
    """X = S^-1 B for a symmetric positive-definite S (n x n, overwritten by its Cholesky
    factor L, S = L L^T) and B (n x m). Returns False when S is not positive definite. The
    substitutions run over the m columns in the innermost loop (independent sums, each in
    the order of the textbook loop: x_i = (b_i - sum_k<i L_ik x_k) / L_ii)."""
    n, m = B.shape
    for j in range(n):
        d = S[j, j]
        for k in range(j):
            d -= S[j, k] * S[j, k]
        if not d > 0.0:
            return False
        S[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            v = S[i, j]
            for k in range(j):
                v -= S[i, k] * S[j, k]
            S[i, j] = v / S[j, j]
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
def largest_eigenvalue(P, work):
    """||P||, the largest eigenvalue of the symmetric P (p x p); ``work`` holds
    ``eigen_work_size(p)`` values: A (p x p, ends as the tridiagonal T in its diagonal and
    subdiagonal; only its lower triangle is used), v, u (p) and the multisection's points,
    pivots and counts."""
    return largest_eigenvalue_near(P, work, 0.0)


@njit(cache=True)
def largest_eigenvalue_near(P, work, guess):
    """``largest_eigenvalue`` given a ``guess`` > 0 close above it (the gain matrix update's
    ||P|| / mu, an upper bound of the new ||P|| up to rounding): the Sturm counts at
    guess (1 - 10^-2k), k = 1..7, and guess (1 + 1e-13), one pass at the multisection's eight
    points, bracket it where they confirm one, in place of Laguerre's iteration (16 steps
    where the largest eigenvalues cluster, as BGF's do near k0); the multisection then ends
    on the same last bit, to a few ulps. ``guess`` 0: Laguerre's bracket."""
    p = P.shape[0]
    A, start = take_matrix(work, 0, p, p)
    v, start = take_vector(work, start, p)
    u, start = take_vector(work, start, p)
    x, start = take_vector(work, start, SECTIONS)
    pivot, start = take_vector(work, start, SECTIONS)
    below, start = take_vector(work, start, SECTIONS)  # counts, as floats
    A[:] = P
    # Householder: A <- H A H with H = I - 2 v v^T / v^T v zeroing column k below the subdiagonal
    for k in range(p - 2):
        norm2 = 0.0
        for i in range(k + 1, p):
            norm2 += A[i, k] * A[i, k]
        if norm2 == 0.0:
            continue
        alpha = -np.sqrt(norm2) if A[k + 1, k] >= 0.0 else np.sqrt(norm2)
        vv = 0.0
        for i in range(k + 1, p):
            v[i] = A[i, k]
        v[k + 1] -= alpha
        for i in range(k + 1, p):
            vv += v[i] * v[i]
        beta = 2.0 / vv
        for i in range(k + 1, p):  # u = beta A v from the lower triangle of A (A symmetric)
            u[i] = 0.0
        for i in range(k + 1, p):
            bv, row = beta * v[i], 0.0
            for j in range(k + 1, i):
                row += A[i, j] * v[j]
                u[j] += A[i, j] * bv
            u[i] += beta * (row + A[i, i] * v[i])
        vu = 0.0
        for i in range(k + 1, p):
            vu += v[i] * u[i]
        half = 0.5 * beta * vu
        for i in range(k + 1, p):  # q = u - (beta/2)(v^T u) v
            u[i] -= half * v[i]
        for i in range(k + 1, p):  # A <- A - v q^T - q v^T, on the lower triangle
            vi, ui = v[i], u[i]
            for j in range(k + 1, i + 1):
                A[i, j] -= vi * u[j] + ui * v[j]
        A[k + 1, k] = alpha
    # T: diagonal d_i = A[i, i], off-diagonal e_i = A[i + 1, i]; lambda_max in [max d, Gershgorin]
    lo, hi = A[0, 0], -np.inf
    for i in range(p):
        radius = (abs(A[i, i - 1]) if i > 0 else 0.0) + (abs(A[i + 1, i]) if i < p - 1 else 0.0)
        lo = max(lo, A[i, i])
        hi = max(hi, A[i, i] + radius)
    # multisection on the Sturm count (u: the squared off-diagonal) down to the last bit: the
    # counts at SECTIONS points of [lo, hi] at once (independent recurrences, in parallel),
    # from Laguerre's bracket where the Sturm counts confirm it, else from Gershgorin's
    for i in range(p):
        v[i] = A[i, i]
        u[i] = A[i, i - 1] * A[i, i - 1] if i > 0 else 0.0
    bracketed = False
    if guess > 0.0:  # the counts at guess (1 - 1e-2), ..., guess (1 - 1e-14), guess (1 + 1e-13)
        for k in range(SECTIONS - 1):
            x[k] = guess * (1.0 - 10.0 ** (-2 * (k + 1)))
        x[SECTIONS - 1] = guess * (1.0 + 1e-13)
        _eigenvalues_below(v, u, x, pivot, below)
        if below[0] < p and below[SECTIONS - 1] == p:
            new_lo, new_hi = x[0], x[SECTIONS - 1]
            for k in range(SECTIONS):
                if below[k] < p:
                    new_lo = x[k]
                elif x[k] < new_hi:
                    new_hi = x[k]
            if lo <= new_lo and new_hi <= hi:
                lo, hi, bracketed = new_lo, new_hi, True
    if not bracketed or (hi - lo) > 1e-13 * hi:  # Laguerre from the bracket's upper end
        lower, upper = _laguerre_bracket(v, u, hi)
        margin = 4.0 * EPSILON * max(abs(lower), abs(upper))
        x[0], x[1] = lower - margin, upper + margin
        _eigenvalues_below(v, u, x[:2], pivot[:2], below[:2])
        if below[0] < p and below[1] == p and lo <= x[0] and x[1] <= hi:
            lo, hi = x[0], x[1]
    while True:
        step = (hi - lo) / (SECTIONS + 1)
        for k in range(SECTIONS):
            x[k] = lo + (k + 1) * step
        if not (lo < x[0] and x[SECTIONS - 1] < hi):
            return hi
        _eigenvalues_below(v, u, x, pivot, below)
        new_lo, new_hi = lo, hi
        for k in range(SECTIONS):  # lambda_max lies above every x with fewer than p below
            if below[k] < p:
                new_lo = x[k]
            elif x[k] < new_hi:
                new_hi = x[k]
        if new_lo == lo and new_hi == hi:
            return hi
        lo, hi = new_lo, new_hi


@njit(cache=True)
def _laguerre_bracket(d, e2, x):
    """[lower, upper] around the largest eigenvalue of the tridiagonal T (diagonal d, squared
    off-diagonal e2, e2[0] = 0) from Laguerre's iteration started at x above every eigenvalue
    (it stays above and converges cubically to a simple largest eigenvalue). At such an x,
    G = sum_j 1/(x - l_j) and H = sum_j 1/(x - l_j)^2 (from the pivots q_i of T - x I and their
    x-derivatives: G = sum q_i'/q_i, H = sum (q_i'/q_i)^2 - q_i''/q_i) bound it:
    x - G/H <= l_max <= x - p/(G + sqrt((p - 1)(p H - G^2))) (the Laguerre step). Stops when
    the bracket is down to 1e-13 relative or after LAGUERRE_STEPS steps (a cluster of
    eigenvalues at the top converges linearly); the caller checks it on the Sturm counts."""
    p = d.shape[0]
    lower, upper = -np.inf, x
    for _ in range(LAGUERRE_STEPS):
        q, dq, ddq, G, H = 1.0, 0.0, 0.0, 0.0, 0.0
        for i in range(p):
            r = e2[i] / q
            q, dq, ddq = d[i] - x - r, -1.0 + r * dq / q, r * (ddq / q - 2.0 * (dq / q) ** 2)
            if q == 0.0:
                q = -EPSILON * (abs(x) + EPSILON)
            g = dq / q
            G += g
            H += g * g - ddq / q
        if not (G > 0.0 and H > 0.0):
            break
        lower = max(lower, x - G / H)
        x = x - p / (G + np.sqrt(max((p - 1) * (p * H - G * G), 0.0)))
        upper = min(upper, x)
        if upper - lower <= 1e-13 * abs(upper):
            break
    return lower, upper


@njit(cache=True)
def _eigenvalues_below(d, e2, x, pivot, below):
    """Sturm counts of the tridiagonal T (diagonal d, squared off-diagonal e2, e2[0] = 0) at
    the points x: below[k], the negative pivots of T - x_k I, is the number of eigenvalues
    below x_k."""
    pivot[:] = 1.0
    below[:] = 0.0
    for i in range(d.shape[0]):
        for k in range(x.shape[0]):
            q = d[i] - x[k] - e2[i] / pivot[k]
            if q == 0.0:
                q = -EPSILON * (abs(x[k]) + EPSILON)
            pivot[k] = q
            if q < 0.0:
                below[k] += 1.0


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
def gain_matrix_update(kind, P, W, PWt, dt, forgetting, k0, norm, work):
    """P at the next sample (``estimation.kernels.gain_matrix_step`` with mu = exp(-lambda T),
    c = (1 - mu) / lambda, or c = T for lambda = 0) and ||P||; ``work`` holds
    ``gain_matrix_work_size(n, p)`` values. Returns (ok, ||P||, lambda)."""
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
    # ||P+|| <= ||P|| / mu (P+ = (P - P W^T S^-1 W P) / mu): the multisection's guess
    return True, largest_eigenvalue_near(P, work[start:], norm / mu), lam
