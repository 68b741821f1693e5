"""Compiled kernels (numba ``@njit(cache=True)``) of the regressor's assembly and of the
prediction model's filter (the equations of ``regressor``), each one call per step over
preallocated arrays; Pinocchio stays the source of the inertial columns.

- ``slotine_li_columns``: Y_SL = Y(q, 0, q_r'') + Y(q, q' + q_r'/4, 0) - Y(q, q' - q_r'/4, 0)
  (c(v + w) - c(v - w) = 4 Gamma(v, w), w = q_r'/4) and the passive columns;
- ``velocity_shifts``: the velocities q' +- e_i/4 of the shifted evaluations of ``all_columns``;
- ``all_columns``: with G_i = Gamma(q', e_i) = Y(q, q' + e_i/4, 0) - Y(q, q' - e_i/4, 0),
  Y = Y(q, 0, q_r'') + sum_i q_r'_i G_i, the momentum regressor Yp = Y(q, 0, q') - Y(q, 0, 0)
  (M q' = Yp pi) and Yg = Y(q, 0, 0) - C^T q' with (C^T q')_i = q' . G_i, then the passive
  columns of each;
- ``passive_columns``: armature (q_r'' in Y, q' in Yp), viscous friction (q'), Coulomb friction
  (sign(q'), or a linear ramp over |q'| < band), joint springs (q - q0) and fixed-tendon springs
  (J_t^T (J_t q - L0)) in Y and Yg;
- ``law_columns``: the law's parameters a from the standard ones, Y_law = Y_std S for the sparse
  S of the base columns and the seed map (``S_ptr``, ``S_index``, ``S_value``: column j of S
  holds S_value[k] in row S_index[k] for k in S_ptr[j]..S_ptr[j + 1]);
- ``passive_and_law_columns``: the passive columns and the law's after
  ``tree_regressor.tree_stack``'s inertial ones;
- ``filter_step``: y+ = mu y + c u (the held effort, exact), Z+ = mu Z + b X_prev + (c - b) X
  for X = Yg - lambda_f Yp (triangle hold), W = lambda_f Yp + Z+.
"""
from __future__ import annotations

from numba import njit

ARMATURE, VISCOUS, COULOMB, JOINT_SPRING = 0, 1, 2, 3
"""Kinds of the passive (non-inertial) standard columns, in the order of ``Columns.names``."""


@njit(cache=True)
def passive_columns(q, dq, ddq_r, coulomb_band, first, kinds, joints, rest, tendon_coef,
                    tendon_rest, Y, Yp, Yg, both):
    """The passive columns first, first + 1, ... of Y (and, with ``both``, of Yp and Yg): column
    first + k of kind kinds[k] on joint joints[k] (rest[k]: q0 of a joint spring), then one per
    fixed tendon spring t: J_t^T (J_t q - L0_t), J_t = tendon_coef[t]."""
    for k in range(kinds.shape[0]):
        j, col, kind = joints[k], first + k, kinds[k]
        if kind == ARMATURE:
            Y[j, col] = ddq_r[j]
            if both:
                Yp[j, col] = dq[j]
            continue
        if kind == VISCOUS:
            value = dq[j]
        elif kind == COULOMB:
            if coulomb_band > 0.0:
                value = min(max(dq[j] / coulomb_band, -1.0), 1.0)
            else:
                value = (dq[j] > 0.0) - (dq[j] < 0.0) + 0.0
        else:
            value = q[j] - rest[k]
        Y[j, col] = value
        if both:
            Yg[j, col] = value
    col = first + kinds.shape[0]
    for t in range(tendon_coef.shape[0]):
        length = -tendon_rest[t]
        for j in range(q.shape[0]):
            length += tendon_coef[t, j] * q[j]
        for j in range(q.shape[0]):
            if tendon_coef[t, j] != 0.0:
                Y[j, col + t] = tendon_coef[t, j] * length
                if both:
                    Yg[j, col + t] = Y[j, col + t]


@njit(cache=True)
def law_columns(standard, rows, S_ptr, S_index, S_value, out):
    """out[r, :, j] = sum_k standard[r, :, S_index[k]] S_value[k] (k in S_ptr[j]..S_ptr[j + 1])
    for r < rows; nothing without a map (S_ptr empty: out is standard)."""
    if S_ptr.shape[0] == 0:
        return
    n = standard.shape[1]
    for r in range(rows):
        for i in range(n):
            for j in range(out.shape[2]):
                value = 0.0
                for k in range(S_ptr[j], S_ptr[j + 1]):
                    value += standard[r, i, S_index[k]] * S_value[k]
                out[r, i, j] = value


@njit(cache=True)
def velocity_shifts(dq, shifted):
    """shifted = (q' + e_i/4 for i < n, then q' - e_i/4): the velocities of ``all_columns``'s
    2n shifted evaluations."""
    n = dq.shape[0]
    for i in range(n):
        for j in range(n):
            shifted[i, j] = shifted[n + i, j] = dq[j]
        shifted[i, i] = dq[i] + 0.25
        shifted[n + i, i] = dq[i] - 0.25


@njit(cache=True)
def quarter_shifts(dq, dq_r, pair):
    """pair = (q' + q_r'/4, q' - q_r'/4)."""
    for i in range(dq.shape[0]):
        w = 0.25 * dq_r[i]
        pair[0, i] = dq[i] + w
        pair[1, i] = dq[i] - w


@njit(cache=True)
def slotine_li_columns(Y_acceleration, Y_plus, Y_minus, q, dq, ddq_r, coulomb_band, kinds,
                       joints, rest, tendon_coef, tendon_rest, standard, S_ptr, S_index, S_value,
                       out):
    """standard[0] = Y_SL (standard parameters) from Y(q, 0, q_r''), Y(q, q' +- q_r'/4, 0);
    out[0] = Y_SL S."""
    Y = standard[0]
    n, ni = Y_acceleration.shape
    for i in range(n):
        for c in range(ni):
            Y[i, c] = Y_acceleration[i, c] + (Y_plus[i, c] - Y_minus[i, c])
    passive_columns(q, dq, ddq_r, coulomb_band, ni, kinds, joints, rest, tendon_coef,
                    tendon_rest, Y, Y, Y, False)
    law_columns(standard, 1, S_ptr, S_index, S_value, out)


@njit(cache=True)
def all_columns(Y_shifted, Y_gravity, Y_acceleration, Y_velocity, q, dq, dq_r, ddq_r,
                coulomb_band, kinds, joints, rest, tendon_coef, tendon_rest, standard, S_ptr,
                S_index, S_value, out, G):
    """standard = (Y_SL, Yp, Yg) in the standard parameters from Pinocchio's regressors
    Y_shifted = (Y(q, q' + e_i/4, 0) for i < n, then Y(q, q' - e_i/4, 0)), Y(q, 0, 0),
    Y(q, 0, q_r'') and Y(q, 0, q'); out = standard S. G (n x n x inertial columns) is a work
    array: G[k] = Gamma(q', e_k) (each matrix of the tuple read once)."""
    Y, Yp, Yg = standard[0], standard[1], standard[2]
    n, ni = Y_gravity.shape
    for k in range(n):
        plus, minus = Y_shifted[k], Y_shifted[n + k]
        for i in range(n):
            for c in range(ni):
                G[k, i, c] = plus[i, c] - minus[i, c]
    for i in range(n):
        for c in range(ni):
            coriolis, transposed = 0.0, 0.0  # C(q, q') q_r' and C^T q'
            for k in range(n):
                coriolis += dq_r[k] * G[k, i, c]
            for j in range(n):
                transposed += dq[j] * G[i, j, c]
            Y[i, c] = Y_acceleration[i, c] + coriolis
            Yp[i, c] = Y_velocity[i, c] - Y_gravity[i, c]
            Yg[i, c] = Y_gravity[i, c] - transposed
    passive_columns(q, dq, ddq_r, coulomb_band, ni, kinds, joints, rest, tendon_coef,
                    tendon_rest, Y, Yp, Yg, True)
    law_columns(standard, 3, S_ptr, S_index, S_value, out)


@njit(cache=True)
def passive_and_law_columns(q, dq, ddq_r, coulomb_band, kinds, joints, rest, tendon_coef,
                            tendon_rest, standard, S_ptr, S_index, S_value, out):
    """The passive columns of standard = (Y_SL, Yp, Yg) after its inertial ones (written by
    ``tree_regressor.tree_stack``), then out = standard S."""
    Y, Yp, Yg = standard[0], standard[1], standard[2]
    passive_columns(q, dq, ddq_r, coulomb_band, 10 * Y.shape[0], kinds, joints, rest,
                    tendon_coef, tendon_rest, Y, Yp, Yg, True)
    law_columns(standard, 3, S_ptr, S_index, S_value, out)


@njit(cache=True)
def filter_step(Yp, Yg, u, lambda_f, mu, b, c, started, Z, X_prev, y, W):
    """(W, y) at this sample (W, y updated in place; Z, X_prev the filter's state). The first
    sample starts the filters consistently: Z = -lambda_f Yp, X_prev = X, W = 0, y = 0."""
    n, p = Yp.shape
    if not started:
        for i in range(n):
            y[i] = 0.0
            for j in range(p):
                Z[i, j] = -lambda_f * Yp[i, j]
                X_prev[i, j] = Z[i, j] + Yg[i, j]
                W[i, j] = 0.0
        return
    for i in range(n):
        y[i] = mu * y[i] + c * u[i]
        for j in range(p):
            X = Yg[i, j] - lambda_f * Yp[i, j]
            Z[i, j] = mu * Z[i, j] + b * X_prev[i, j] + (c - b) * X
            X_prev[i, j] = X
            W[i, j] = lambda_f * Yp[i, j] + Z[i, j]
