"""||P||, the largest eigenvalue of the estimators' symmetric positive-definite gain matrix P
(what BGF's forgetting rate lambda0 (1 - ||P|| / k0) reads, report eq. 2.20-2.21): exact
(``largest_eigenvalue``), and tracked from step to step within a certified tolerance
(``largest_eigenvalue_tracked``, what the gain matrix update uses). Compiled (numba
``@njit(cache=True)``), over preallocated work arrays.

- ``largest_eigenvalue(P, work)``: by Householder reduction to a tridiagonal T (Golub & Van
  Loan, Algorithm 8.3.1, on the lower triangle), then bisection on the Sturm count of T (the
  number of eigenvalues below x is the number of negative pivots of T - x I; eight points of the
  bracket at a time) down to the last bit, from the bracket of Laguerre's iteration on
  det(T - x I) started at Gershgorin's bound (``_laguerre_bracket``, cubic for a simple largest
  eigenvalue) where the Sturm counts confirm it, else from Gershgorin's bracket; given a guess
  just above (``largest_eigenvalue_near``: ||P_old|| / mu in the gain matrix update), from the
  bracket the counts confirm around it. Equal to LAPACK dsyev's largest eigenvalue to a few
  1e-16 relative (2.2e-15 at most on the gain matrices of a composite run and random
  matrices). O(p^3): 4 p^3 / 3 flops, 19 us at p = 36 and 45 us at p = 50 (issue 25).
- ``largest_eigenvalue_tracked(P, state, mu, guess, tolerance, work)``: an upper bound of ||P||
  at most ``tolerance`` (relative) above it, in O(p^2) on most steps (issue 25). The gain matrix
  update ``P+ = (P - P W^T S^-1 W P) / mu`` gives ``P+ <= P / mu`` (the subtracted term is
  positive semidefinite), so every eigenvalue of P+ is at most the same one of P over mu
  (Courant-Fischer): a bound ``b2`` of the second eigenvalue carries over as ``b2 / mu``. From
  the last step's Ritz vector, Lanczos (full reorthogonalisation, at most LANCZOS_STEPS
  products with P by BLAS) gives a unit x with ``theta = x^T P x`` and ``r = P x - theta x``;
  with ``g = theta - b2 > |r|``, every eigenvalue but the largest lies at least g below theta,
  hence (Temple's inequality, with the weight of x on the top eigenvector bounded through
  ``|r|^2 >= (1 - c1^2) g^2``)
  ``theta <= ||P|| <= theta + |r|^2 / (g - |r|^2 / g)``.
  That bound, plus 4 p eps theta for rounding, is taken when it is within ``tolerance`` of
  theta. Where it is not (the top eigenvalues clustered within MIN_GAP, as BGF's are at k0 for
  the first 2-3 s from P(0) = I, or Lanczos not converged), a shifted Cholesky certificate
  (``_shifted_cholesky_bound``, O(p^3 / 3) flops, one factorisation on most steps, two at
  most, by LAPACK's dpotrf: ``cholesky.cholesky_lower``): if ``sigma I - P = L L^T`` has
  positive pivots, every eigenvalue of P lies below sigma. Inverse iteration
  ``x <- (sigma0 I - P)^-1 x`` with sigma0 = ``guess``, just above ||P||, converges at the rate
  (sigma0 - lambda_1) / (sigma0 - lambda_2), fast in the cluster however close lambda_2 is,
  since lambda_1 is closer still to sigma0. The same factor then bounds ||P|| from below and
  above through Temple's inequality on (sigma0 I - P)^-1 (``_inverse_temple_bound``, one more
  solve, O(p^2)): its top eigenvalue 1 / (sigma0 - lambda_1) stands far above the second,
  at most 1 / (sigma0 - b2), wherever b2 lies below lambda_1 by several times
  sigma0 - lambda_1, as a b2 renewed to the last bits (SECOND_BOUND_PASSES) does in BGF's
  cluster after its first few hundred steps. Where it does not, the factorisation at sigma0
  bounds ||P|| when ``theta = x^T P x`` is within ``tolerance`` of sigma0, else the one at
  ``sigma1 = theta (1 + tolerance / 2)``. The exact kernel runs where neither holds, and where b2
  has served no certificate for SECOND_BOUND_RENEWAL steps (no gap): it renews b2 from its
  tridiagonal's Sturm counts.
  ``state`` holds the Ritz vector (p), b2, the steps since b2 was renewed or last served the
  shifted certificate, and the count of exact solves.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cholesky import cholesky_lower
from .work_arrays import take_matrix, take_vector

EPSILON = np.finfo(np.float64).eps
SECTIONS = 8
"""Points of the Sturm multisection at a time."""
LAGUERRE_STEPS = 16
NORM_TOLERANCE = 1e-13
"""How far (relative) the tracked ||P|| may lie above the exact one."""
LANCZOS_STEPS = 12
"""Most Lanczos steps of the tracked ||P|| before the exact kernel."""
MIN_GAP = 1e-3
"""Below this relative gap between ||P|| and the bound of the second eigenvalue, the shifted
Cholesky certificate at once (Temple's bound from Lanczos would need a residual Lanczos does not
reach)."""
SECOND_BOUND_PASSES = 16
"""Multisection passes of the second eigenvalue's bound after an exact solve: to 9^-16 (5e-16)
of ||P|| above lambda_2, so that the bound lies below lambda_1 wherever BGF's cluster has
separated them (gaps of 5e-16 to 1e-4 of ||P|| in the Panda's first 2 s)."""
SECOND_BOUND_RENEWAL = 32
"""Steps in which the bound of the second eigenvalue served no certificate (no gap) after which
the exact kernel runs to renew it, in place of the shifted Cholesky certificate."""
INVERSE_ITERATIONS = 3
"""Steps of inverse iteration before the Cholesky certificate's Rayleigh quotient."""


def eigen_work_size(p: int) -> int:
    """Length of ``largest_eigenvalue``'s work array for a p x p matrix."""
    return p * p + 2 * p + 3 * SECTIONS


@njit(cache=True)
def _exact_work(work, p):
    """The exact kernel's arrays in ``work``: A (p x p), the tridiagonal's diagonal and squared
    off-diagonal (p each), the multisection's points, pivots and counts (SECTIONS each), and
    the index after them."""
    A, start = take_matrix(work, 0, p, p)
    d, start = take_vector(work, start, p)
    e2, start = take_vector(work, start, p)
    x, start = take_vector(work, start, SECTIONS)
    pivot, start = take_vector(work, start, SECTIONS)
    below, start = take_vector(work, start, SECTIONS)  # counts, as floats
    return A, d, e2, x, pivot, below, start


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
    A, v, u, x, pivot, below, _ = _exact_work(work, p)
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



def norm_state_size(p: int) -> int:
    """Length of the tracked ||P||'s state: the Ritz vector (p), the bound of the second
    eigenvalue, the steps since that bound was renewed or last served the shifted certificate,
    and the count of exact solves (last)."""
    return p + 3


def norm_work_size(p: int) -> int:
    """Length of ``largest_eigenvalue_tracked``'s work array for a p x p matrix."""
    return eigen_work_size(p) + (LANCZOS_STEPS + 1) * p + 5 * LANCZOS_STEPS


def initial_norm_state(P: np.ndarray) -> np.ndarray:
    """The tracked ||P||'s state for P (at the start and on a reset; numpy, not per step): the
    top eigenvector, the second eigenvalue plus 4 p eps ||P|| (-inf for p = 1), renewed 0 steps
    ago, no exact solve."""
    p = P.shape[0]
    values, vectors = np.linalg.eigh(P)
    state = np.zeros(norm_state_size(p))
    state[:p] = vectors[:, -1]
    state[p] = values[-2] + 4.0 * p * EPSILON * abs(values[-1]) if p > 1 else -np.inf
    return state


@njit(cache=True)
def largest_eigenvalue_tracked(P, state, mu, guess, tolerance, work):
    """An upper bound of ||P|| at most ``tolerance`` (relative) above it, for the P the gain
    matrix update made with ``mu`` from a P whose ``state`` this is (module docstring);
    ``guess`` = ||P_old|| / mu, an upper bound of ||P||. ``work`` holds ``norm_work_size(p)``
    values. ``tolerance`` 0: the exact kernel on every step. Updates ``state``."""
    p = P.shape[0]
    _, d, e2, x, pivot, below, end = _exact_work(work, p)
    second = state[p] / mu + 4.0 * p * EPSILON * guess  # every eigenvalue of P <= P_old / mu
    state[p] = second
    state[p + 1] += 1.0
    if tolerance > 0.0:
        gap = guess - second > MIN_GAP * guess
        if gap:
            bound = _lanczos_bound(P, state[:p], second, tolerance, work[end:])
            if bound > 0.0:
                return bound
        if gap or state[p + 1] < SECOND_BOUND_RENEWAL:
            A, _ = take_matrix(work, 0, p, p)  # the exact kernel's A, d and e2: free until it runs
            bound, served = _shifted_cholesky_bound(P, state[:p], guess, second, tolerance, A, d,
                                                    e2)
            if served:  # b2 certified the bound: not stale
                state[p + 1] = 0.0
            if bound > 0.0:
                return bound
    norm = largest_eigenvalue_near(P, work, guess)  # leaves its tridiagonal in d, e2
    state[p] = _second_eigenvalue_bound(d, e2, norm, x, pivot, below)
    state[p + 1] = 0.0
    state[p + 2] += 1.0
    return norm


@njit(cache=True)
def _shifted_cholesky_bound(P, ritz, guess, second, tolerance, L, w, inverse):
    """An upper bound of ||P|| within ``tolerance`` of a lower one, certified by the Cholesky
    factorisation of sigma0 I - P (module docstring), from INVERSE_ITERATIONS steps of inverse
    iteration at sigma0 = ``guess`` (1 + 4 p eps) started at ``ritz`` (the last Ritz vector,
    replaced by the new one); then Temple's bound on (sigma0 I - P)^-1 given ``second`` >= the
    second eigenvalue (``_inverse_temple_bound``), else a second factorisation at
    sigma1 = theta (1 + tolerance / 2). Returns (bound, whether ``second`` certified it); bound
    -1 where no factorisation succeeds. L (p x p), w and inverse (p): work."""
    p = P.shape[0]
    sigma = guess * (1.0 + 4.0 * p * EPSILON)
    if not _cholesky_shifted(P, sigma, L, inverse):
        return -1.0, False
    size = _dot(ritz, ritz)
    if not (size > 0.0 and math.isfinite(size)):
        ritz[:] = 1.0
    for _ in range(INVERSE_ITERATIONS):
        _cholesky_solve(L, inverse, ritz)
        _normalise(ritz)
    bound = _inverse_temple_bound(L, inverse, ritz, sigma, second, tolerance, w)
    if bound > 0.0:
        return bound, True
    np.dot(P, ritz, w)  # BLAS dgemv
    theta = _dot(ritz, w)
    if not theta > 0.0:
        return -1.0, False
    if sigma - theta <= tolerance * theta:
        return sigma, False
    sigma = theta * (1.0 + 0.5 * tolerance)
    if _cholesky_shifted(P, sigma, L, inverse):
        return sigma + 4.0 * p * EPSILON * theta, False
    return -1.0, False


@njit(cache=True)
def _inverse_temple_bound(L, inverse, x, sigma, second, tolerance, y):
    """An upper bound of ||P|| from the factor L L^T = M = sigma I - P (``inverse``: 1 / L_jj)
    and a unit x near its top eigenvector, given ``second`` >= lambda_2 of P; -1 where it is
    not within ``tolerance`` of the lower bound. The eigenvalues of M^-1 are
    1 / (sigma - lambda_i): the largest 1 / delta_1 stands far above the second,
    beta2 = 1 / (sigma - second), wherever lambda_1 - lambda_2 is large against
    delta_1 = sigma - lambda_1 (in BGF's cluster both grow from the start: gaps of 4e-11 and
    1e-6 of ||P|| against delta_1 of 1e-13 and 7e-10 at 0.4 and 1 s of the Panda's path), so
    that Temple's bound (``_temple_upper``) on M^-1 from y = M^-1 x,
    rho = x^T y and r = y - rho x is sharp: rho <= 1 / delta_1 <= t, hence
    sigma - 1 / rho <= lambda_1 <= sigma - 1 / t. Plus 4 p eps sigma for the rounding of the
    factorisation and the solve (their backward errors, of order p eps ||M|| <= p eps sigma,
    move delta_1 by as much), as the factorisation certificate allows. One solve, O(p^2), in
    place of the second factorisation."""
    p = x.shape[0]
    if not second < sigma:
        return -1.0
    y[:] = x
    _cholesky_solve(L, inverse, y)
    rho = _dot(x, y)
    r2 = 0.0
    for i in range(p):
        r = y[i] - rho * x[i]
        r2 += r * r
    upper = _temple_upper(rho, r2, 1.0 / (sigma - second))
    if not (upper > 0.0 and rho > 0.0):
        return -1.0
    lower = sigma - 1.0 / rho
    bound = sigma - 1.0 / upper + 4.0 * p * EPSILON * sigma
    return bound if lower > 0.0 and bound - lower <= tolerance * lower else -1.0


@njit(cache=True)
def _temple_upper(theta, r2, second):
    """Temple's upper bound of the largest eigenvalue of a symmetric matrix from the Rayleigh
    quotient theta of a unit x and its squared residual r2 = |A x - theta x|^2, given
    ``second`` >= its second eigenvalue: with g = theta - second > |r|, every other eigenvalue
    lies at least g below theta, hence (the weight of x on the top eigenvector bounded through
    |r|^2 >= (1 - c1^2) g^2) lambda_1 <= theta + r2 / (g - r2 / g); -1 where g <= |r|."""
    gap = theta - second
    if not (gap > 0.0 and gap * gap > r2):
        return -1.0
    return theta + r2 / (gap - r2 / gap)


@njit(cache=True)
def _cholesky_shifted(P, sigma, L, inverse):
    """L L^T = sigma I - P from P's lower triangle (L lower, by rows; LAPACK's dpotrf,
    ``cholesky.cholesky_lower``), and ``inverse`` = 1 / L_jj for the substitutions; False when
    a pivot is not positive (an eigenvalue of P at or above sigma, up to rounding)."""
    p = P.shape[0]
    for i in range(p):
        for j in range(i):
            L[i, j] = -P[i, j]
        L[i, i] = sigma - P[i, i]
    if not cholesky_lower(L):
        return False
    for i in range(p):
        inverse[i] = 1.0 / L[i, i]
    return True


@njit(cache=True, fastmath={"reassoc", "contract"})
def _cholesky_solve(L, inverse, b):
    """b <- (L L^T)^-1 b (``inverse``: 1 / L_jj): forward substitution by rows, then back
    substitution by rows of L too (x_i = b_i / L_ii, then b_k -= L_ik x_i for k < i), so that
    both read L contiguously; the sums may be reassociated (vectorised): inverse iteration's
    vector is not trusted (theta is recomputed from P, and only a factorisation certifies), and
    where ``_inverse_temple_bound`` uses a solve, what it allows for is the substitutions'
    backward error, which does not depend on the order of the sums."""
    p = L.shape[0]
    for i in range(p):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s * inverse[i]
    for i in range(p - 1, -1, -1):
        x = b[i] * inverse[i]
        b[i] = x
        for k in range(i):
            b[k] -= L[i, k] * x


@njit(cache=True, fastmath={"reassoc", "contract"})
def _lanczos_bound(P, ritz, second, tolerance, work):
    """Temple's upper bound of ||P|| from Lanczos started at ``ritz`` (the last Ritz vector,
    replaced by the new one), given ``second`` >= the second eigenvalue: the bound when it is
    within ``tolerance`` of the Rayleigh quotient, else -1. The sums may be reassociated
    (vectorised): the Krylov basis only has to make a good x; the bound is Temple's for that x,
    with theta = x^T P x in index order (``_dot``) and 4 p eps theta for its rounding."""
    p = P.shape[0]
    Q, start = take_matrix(work, 0, LANCZOS_STEPS, p)
    w, start = take_vector(work, start, p)
    alpha, start = take_vector(work, start, LANCZOS_STEPS)
    beta, start = take_vector(work, start, LANCZOS_STEPS)
    e2, start = take_vector(work, start, LANCZOS_STEPS)
    y, start = take_vector(work, start, LANCZOS_STEPS)
    c, start = take_vector(work, start, LANCZOS_STEPS)
    size = _dot(ritz, ritz)
    if not (size > 0.0 and math.isfinite(size)):
        ritz[:] = 1.0
    Q[0] = ritz
    _normalise(Q[0])
    steps = LANCZOS_STEPS
    for j in range(LANCZOS_STEPS):
        np.dot(P, Q[j], w)  # BLAS dgemv
        alpha[j] = _dot(Q[j], w)
        for _ in range(2):  # w <- w minus its part in the Krylov basis (twice: full orthogonality)
            for k in range(j + 1):
                overlap = 0.0
                for i in range(p):
                    overlap += Q[k, i] * w[i]
                for i in range(p):
                    w[i] -= overlap * Q[k, i]
        beta[j] = math.sqrt(_dot(w, w))
        e2[j] = beta[j - 1] * beta[j - 1] if j > 0 else 0.0
        theta = _tridiagonal_top_pair(alpha[:j + 1], beta[:j + 1], e2[:j + 1], y[:j + 1], c)
        residual = beta[j] * abs(y[j])  # |P x - theta x| of the Ritz pair, in exact arithmetic
        gap = theta - second
        if not beta[j] > EPSILON * abs(theta) or j == LANCZOS_STEPS - 1 or j + 1 == p or (
                gap > residual and residual * residual / (gap - residual * residual / gap)
                <= 0.5 * tolerance * theta):
            steps = j + 1
            break
        for i in range(p):
            Q[j + 1, i] = w[i] / beta[j]
    x = ritz  # the new Ritz vector x = Q^T y in its place, then its Rayleigh quotient and residual
    for i in range(p):
        s = 0.0
        for k in range(steps):
            s += y[k] * Q[k, i]
        x[i] = s
    _normalise(x)
    np.dot(P, x, w)
    theta = _dot(x, w)
    r2 = 0.0
    for i in range(p):
        r = w[i] - theta * x[i]
        r2 += r * r
    upper = _temple_upper(theta, r2, second)
    if not (theta > 0.0 and upper > 0.0):
        return -1.0
    bound = upper + 4.0 * p * EPSILON * theta
    return bound if bound - theta <= tolerance * theta else -1.0


@njit(cache=True)
def _tridiagonal_top_pair(d, b, e2, y, c):
    """The largest eigenvalue of the symmetric tridiagonal T (diagonal d, off-diagonal b, its
    squares e2 with e2[0] = 0), by Laguerre's iteration from above Gershgorin's bound, and its
    unit eigenvector in y, by two steps of inverse iteration just above it: (T - sigma I) is
    negative definite there, so elimination without pivoting (the multipliers in c) is stable."""
    m = d.shape[0]
    top = -np.inf
    for i in range(m):
        radius = (abs(b[i - 1]) if i > 0 else 0.0) + (abs(b[i]) if i < m - 1 else 0.0)
        top = max(top, d[i] + radius)
    top += 1e-12 * abs(top) + 1e-300
    theta = _laguerre_bracket(d, e2, top)[1] if m > 1 else d[0]
    sigma = theta + 1e-10 * abs(theta) + 1e-300
    y[:] = 1.0
    for _ in range(2):  # y <- (T - sigma I)^-1 y, normalised
        pivot = d[0] - sigma
        y[0] /= pivot
        for i in range(1, m):
            c[i - 1] = b[i - 1] / pivot
            pivot = d[i] - sigma - c[i - 1] * b[i - 1]
            y[i] = (y[i] - b[i - 1] * y[i - 1]) / pivot
        for i in range(m - 2, -1, -1):
            y[i] -= c[i] * y[i + 1]
        _normalise(y)
    return theta


@njit(cache=True)
def _dot(a, b):
    """sum_i a_i b_i, in index order."""
    total = 0.0
    for i in range(a.shape[0]):
        total += a[i] * b[i]
    return total


@njit(cache=True)
def _normalise(v):
    """v <- v / |v|."""
    scale = 1.0 / math.sqrt(_dot(v, v))
    for i in range(v.shape[0]):
        v[i] *= scale


@njit(cache=True)
def _second_eigenvalue_bound(d, e2, top, x, pivot, below):
    """An upper bound of the second eigenvalue of the tridiagonal T (diagonal d, squared
    off-diagonal e2) whose largest is ``top``: SECOND_BOUND_PASSES passes of the multisection
    on [0, top] (P is positive definite); a point with at most one eigenvalue above it bounds
    the second. ``top`` itself where the top is clustered (no gap found); -inf for p = 1."""
    p = d.shape[0]
    if p == 1:
        return -np.inf
    lo, hi = 0.0, top
    for _ in range(SECOND_BOUND_PASSES):
        step = (hi - lo) / (SECTIONS + 1)
        for k in range(SECTIONS):
            x[k] = lo + (k + 1) * step
        _eigenvalues_below(d, e2, x, pivot, below)
        new_lo, new_hi = lo, hi
        for k in range(SECTIONS):
            if below[k] <= p - 2:  # two eigenvalues at or above x[k]: the second is too
                new_lo = x[k]
            elif x[k] < new_hi:
                new_hi = x[k]
        lo, hi = new_lo, new_hi
        if hi - lo <= EPSILON * top:  # down to the last bits
            break
    return hi + 4.0 * p * EPSILON * top
