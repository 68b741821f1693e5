"""Compiled kernels (numba ``@njit(cache=True)``) of the laws' per-step arithmetic: one call per
step over preallocated arrays, the loops written as the equations read (``adaptive`` and
``pid_family`` give the equations and their sources; the textbook-form tests are the oracles).
Compiled code is cached on disk (``__pycache__`` beside this file): a fresh clone compiles once,
later processes load it; ``warm_up(law)`` compiles or loads a law's kernels when it is built, so
that no step waits for the compiler.

Slotine-Li laws (report eq. 2.3-2.5, 2.8, 2.25, 3.11, 3.12):
- ``slotine_li_errors``: q~ = q - q_d, s = q~' + Lambda q~, q_r' = q_d' - Lambda q~,
  q_r'' = q_d'' - Lambda q~'; ``slotine_li_errors_shifted``: with the regressor's shifted
  velocities q' +- e_i/4 (indirect, composite);
- ``slotine_li_effort``: tau = Y a^ - KD s;
- ``direct_step``: the effort, then a^ <- a^ - T Gamma Y^T s, projected onto the bounds;
- ``prediction_error_step`` (indirect, composite): W, y by the filter, the effort,
  e = W a^ - y, the composite drift a^ <- a^ - k1 T P Y^T s, the prediction update of a^
  (backward Euler), the gain matrix P and ||P|| (``estimation.kernels``), the projection;
  its products with P (P W^T, P Y^T s: p^2 n and p^2 multiply-adds) by BLAS (``np.dot`` into
  the work array).

PID family (Choi et al. 2003; Nicosia & Tomei 1993): ``pid_step``, ``robust_step``,
``self_tuning_step``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..estimation import kernels as estimation
from ..estimation.work_arrays import take_matrix, take_vector
from ..model import kernels as model
from .stepping import LawSnapshot

OK, GAIN_MATRIX_FAILED, PREDICTION_UPDATE_FAILED = 0, 1, 2


@njit(cache=True)
def slotine_li_errors(q, dq, q_d, dq_d, ddq_d, lam, s, dq_r, ddq_r):
    """s = q~' + Lambda q~, q_r' = q_d' - Lambda q~, q_r'' = q_d'' - Lambda q~' (q~ = q - q_d)."""
    for i in range(q.shape[0]):
        e, de = q[i] - q_d[i], dq[i] - dq_d[i]
        s[i] = de + lam[i] * e
        dq_r[i] = dq_d[i] - lam[i] * e
        ddq_r[i] = ddq_d[i] - lam[i] * de


@njit(cache=True)
def slotine_li_errors_shifted(q, dq, q_d, dq_d, ddq_d, lam, s, dq_r, ddq_r, velocities):
    """``slotine_li_errors`` and the velocities q' +- e_i/4 of the regressor's shifted
    evaluations (``model.velocity_shifts``), in one call."""
    slotine_li_errors(q, dq, q_d, dq_d, ddq_d, lam, s, dq_r, ddq_r)
    model.velocity_shifts(dq, velocities)


@njit(cache=True)
def row_dot(M, i, x):
    """(M x)_i, summed over the columns in order."""
    total = 0.0
    for j in range(M.shape[1]):
        total += M[i, j] * x[j]
    return total


@njit(cache=True)
def transpose_times(Y, s, out):
    """out = Y^T s (p values from an n x p Y and n values s)."""
    n, p = Y.shape
    out[:] = 0.0
    for j in range(p):
        for i in range(n):
            out[j] += s[i] * Y[i, j]


@njit(cache=True)
def slotine_li_effort(Y, a, minus_kd, s, estimate, tau):
    """tau = Y a^ - KD s, with a^ recorded as this sample's estimate."""
    estimate[:] = a
    for i in range(Y.shape[0]):
        tau[i] = minus_kd[i] * s[i] + row_dot(Y, i, a)


@njit(cache=True)
def project(a, lower, upper, bounded):
    """a^ onto the box [lower, upper]."""
    if bounded:
        for j in range(a.shape[0]):
            a[j] = min(max(a[j], lower[j]), upper[j])


@njit(cache=True)
def direct_step(Y, s, minus_kd, gamma_dt, a, estimate, tau, lower, upper, bounded, Ys):
    """tau = Y a^ - KD s, then a^ <- a^ - (Gamma T) Y^T s (forward Euler of report eq. 2.4);
    Ys (p) is a work array."""
    slotine_li_effort(Y, a, minus_kd, s, estimate, tau)
    transpose_times(Y, s, Ys)
    for j in range(a.shape[0]):
        a[j] -= row_dot(gamma_dt, j, Ys)
    project(a, lower, upper, bounded)


def prediction_error_work_size(n: int, p: int) -> int:
    """Length of ``prediction_error_step``'s work array for n joints and p parameters."""
    return 5 * n * p + p * p + 4 * n + 4 * p + n * n + estimation.gain_matrix_work_size(n, p)


@njit(cache=True)
def prediction_error_step(regressors, applied, s, minus_kd, a, sliding_variable, estimate, tau,
                          lambda_f, mu_f, b_f, c_f, started, Z, X_prev, y, W, e, P, kind, dt,
                          forgetting, k0, norm, norm_state, tolerance, hR, h, tracking, lower,
                          upper, bounded, work):
    """One step of the indirect (``tracking`` False) or composite law after the regressor
    (``regressors`` = (Y, Yp, Yg) stacked, 3 x n x p), from s of this sample: W, y (the
    filter's state Z, X_prev, y, W), tau = Y a^ - KD s, e = W a^ - y, a^ <- a^ - k1 T P Y^T s
    (composite), the prediction update of a^, P and ||P|| (tracked within ``tolerance`` from
    ``norm_state``), the projection of a^. The new state is computed in ``work``
    (``prediction_error_work_size(n, p)`` values) and written back only when every solve
    succeeded (transactional: a^, P, ||P||'s state, the filter, tau, s, the recorded estimate,
    e). Returns (status, ||P||, lambda) with status OK or the stage that failed."""
    n, p = W.shape
    Y, Yp, Yg = regressors[0], regressors[1], regressors[2]
    Z1, start = take_matrix(work, 0, n, p)
    X1, start = take_matrix(work, start, n, p)
    W1, start = take_matrix(work, start, n, p)
    PWt, start = take_matrix(work, start, p, n)
    U, start = take_matrix(work, start, p, n)
    P1, start = take_matrix(work, start, p, p)
    S, start = take_matrix(work, start, n, n)
    y1, start = take_vector(work, start, n)
    tau1, start = take_vector(work, start, n)
    e1, start = take_vector(work, start, n)
    Wb, start = take_vector(work, start, n)
    estimate1, start = take_vector(work, start, p)
    a1, start = take_vector(work, start, p)
    Ys, start = take_vector(work, start, p)
    PYs, start = take_vector(work, start, p)
    Z1[:], X1[:], y1[:], W1[:] = Z, X_prev, y, W
    model.filter_step(Yp, Yg, applied, lambda_f, mu_f, b_f, c_f, started, Z1, X1, y1, W1)
    slotine_li_effort(Y, a, minus_kd, s, estimate1, tau1)
    for i in range(n):  # e = W a^ - y
        e1[i] = row_dot(W1, i, a) - y1[i]
    a1[:], P1[:] = a, P
    np.dot(P, W1.T, PWt)  # P W^T (p^2 n): BLAS's dgemm, into the work array
    if tracking:  # a^ <- a^ - k1 T P Y^T s; P (Y^T s) by BLAS's dgemv
        transpose_times(Y, s, Ys)
        np.dot(P, Ys, PYs)
        for i in range(p):
            a1[i] -= h * PYs[i]
    if not estimation.prediction_update(a1, PWt, hR, W1, y1, U, S, Wb):
        return PREDICTION_UPDATE_FAILED, norm, 0.0
    ok, norm1, lam = estimation.gain_matrix_update(kind, P1, W1, PWt, dt, forgetting, k0, norm,
                                                   norm_state, tolerance, work[start:])
    if not ok:
        return GAIN_MATRIX_FAILED, norm, 0.0
    project(a1, lower, upper, bounded)
    Z[:], X_prev[:], y[:], W[:] = Z1, X1, y1, W1
    a[:], P[:], tau[:], estimate[:], e[:], sliding_variable[:] = a1, P1, tau1, estimate1, e1, s
    return OK, norm1, lam


# -- PID family ------------------------------------------------------------------------------
@njit(cache=True)
def pid_step(q, dq, q_d, dq_d, effort_limit, dt, Kp, KI, I_min, I_max, inv_g2, gain, K_bound,
             tuning_dt, s_target, integral, s, u):
    """Choi 2003 eq. (3)-(4): e = q_d - q; the integral of e with anti-windup (clamped to
    [I_min, I_max]; frozen where the last command u exceeded the effort limit L in the
    direction e pushes, (u - clip(u, -L, L)) e > 0);
    s = e' + Kp e + KI int(e); auto-tuning (``tuning_dt`` = Gamma T, empty: fixed gains)
    K^ += Gamma T s^2 outside |s| <= s_target, K^ <= K_bound; tau = (K + gamma^-2) s."""
    for i in range(q.shape[0]):
        e = q_d[i] - q[i]
        excess = u[i] - min(max(u[i], -effort_limit[i]), effort_limit[i])
        if not excess * e > 0.0:
            integral[i] += e * dt
        integral[i] = max(min(integral[i], I_max[i]), I_min[i])
        s[i] = (dq_d[i] - dq[i]) + Kp[i] * e + KI[i] * integral[i]
        if tuning_dt.shape[0] > 0:
            if abs(s[i]) > s_target[i]:
                gain[i] += s[i] * s[i] * tuning_dt[i]
            gain[i] = min(gain[i], K_bound[i])
        u[i] = (gain[i] + inv_g2) * s[i]


@njit(cache=True)
def robust_step(q, dq, q_d, dq_d, k, k0, k1, damping_max, e2, u):
    """Nicosia-Tomei Theorem 1, eq. (29): e2 = (q' - q_d') + k (q - q_d),
    d = k0 + k1 (|q'|^2 + |q_d'|^2) (at most damping_max), u = -d e2; returns d."""
    speed2, reference2 = 0.0, 0.0
    for i in range(q.shape[0]):
        speed2 += dq[i] * dq[i]
        reference2 += dq_d[i] * dq_d[i]
    d = min(k0 + k1 * (speed2 + reference2), damping_max)
    for i in range(q.shape[0]):
        e2[i] = (q[i] - q_d[i]) * k + dq[i] - dq_d[i]
        u[i] = e2[i] * -d
    return d


@njit(cache=True)
def self_tuning_step(q, dq, q_d, K, Gamma_dt, dt, l1, l1_bound, damping_max, z, theta, u):
    """Nicosia-Tomei Theorem 2: z = q' + K (q - q_d), u = -l1^ z (1 + |q'|^2) + theta^ (the
    velocity gain at most damping_max), theta^ <- theta^ - Gamma T z,
    l1^ <- l1^ + T (1 + |q'|^2) |z|^2 (at most l1_bound); returns the new l1^."""
    speed2 = 0.0
    for i in range(q.shape[0]):
        speed2 += dq[i] * dq[i]
    w = 1.0 + speed2
    d = min(l1 * w, damping_max)
    zz = 0.0
    for i in range(q.shape[0]):
        z[i] = (q[i] - q_d[i]) * K[i] + dq[i]
        u[i] = z[i] * -d + theta[i]
        theta[i] -= z[i] * Gamma_dt[i]
        zz += z[i] * z[i]
    return min(l1 + dt * w * zz, l1_bound)


def warm_up(law) -> None:
    """Compile (a fresh clone's first run) or load from the on-disk cache the kernels ``law``
    steps with, on the argument types of its steps, so that no step waits for the compiler:
    one step from a zero state, after which every array and value of the law (and of its
    filter and gain matrix) is put back as it was (``stepping.LawSnapshot``)."""
    snapshot = LawSnapshot(law)
    snapshot.save()
    zero = np.zeros(law.n)
    try:
        law.compute(zero, zero, zero, zero, zero, zero.copy() if law.has_estimator else None)
    finally:
        snapshot.restore()
