"""The regressor stack (Y_SL, Yp, Yg) of a tree of one-degree-of-freedom joints in one compiled
pass (numba ``@njit(cache=True)``), instead of the 2n + 3 Pinocchio regressor evaluations of
``regressor.StandardRegressor.all`` (issue 25: their cost grew with n times the work of one).

Spatial algebra as Pinocchio's (motion = (linear, angular), force = (force, moment), each link's
quantities in its joint frame; liMi = jointPlacement * M_J(q)), with the twists of two velocity
vectors, v_i of q' and r_i of q_r', and per link i (parent k):

    v_i = iX_k v_k + S_i q'_i,   r_i = iX_k r_k + S_i q_r'_i,   gamma_i = iX_k gamma_k,
    alpha_i = iX_k alpha_k + S_i q_r''_i + (v_i x S_i q_r'_i + r_i x S_i q'_i) / 2,

gamma_0 = alpha_0 = -gravity. The body regressor of a link's force is linear in its acceleration
a, ``A(a)`` (I a = A(a) pi_i), and quadratic in its twist (v x* I v); the Slotine-Li force
takes the polarisation B(v, r) = (v x* I r + r x* I v) / 2 of the quadratic part, so that
Y_SL pi = M q_r'' + C(q, q') q_r' + g with the Christoffel C (the polarisation of
c(u) = C(q, u) u, as ``StandardRegressor.all`` takes it from c(q' + e/4) - c(q' - e/4)):

    F_SL,i = A(alpha_i) + B(v_i, r_i),   F_g,i = A(gamma_i),   H_i = A(v_i) (momentum).

Rows: with the motion vectors of joint l expressed in link i's frame, j_li = iX_l S_l and
m_li = iX_l (v_l x S_l) (l an ancestor of i or i itself; the derivative of v_i in q_l), the
columns of link i in row l are

    Y_SL = j_li^T F_SL,i,   Yp = j_li^T H_i (M q' = Yp pi),   Yg = j_li^T F_g,i - m_li^T H_i,

the last since (C^T q')_l = dT/dq_l = sum_i m_li^T I_i v_i for the Christoffel C (T the
kinetic energy). Equal to the Pinocchio path to rounding (tests: 1e-12 relative on random
states of every packaged robot).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit

REVOLUTE, PRISMATIC = 0, 1
ALIGNED = {"JointModelRX": (REVOLUTE, 0), "JointModelRY": (REVOLUTE, 1),
           "JointModelRZ": (REVOLUTE, 2), "JointModelPX": (PRISMATIC, 0),
           "JointModelPY": (PRISMATIC, 1), "JointModelPZ": (PRISMATIC, 2)}
UNALIGNED = {"JointModelRevoluteUnaligned": REVOLUTE, "JointModelPrismaticUnaligned": PRISMATIC}


class TreeModel:
    """The arrays of ``tree_stack`` for a Pinocchio model of one-degree-of-freedom revolute or
    prismatic joints (``supported`` says whether it is one), and the kernel's work arrays."""

    def __init__(self, model: pin.Model):
        n = model.njoints - 1
        self.supported = model.nq == model.nv == n
        self.kind = np.zeros(n, np.int64)
        self.aligned = np.full(n, -1, np.int64)
        self.axis = np.zeros((n, 3))
        self.parent = np.array([model.parents[i + 1] - 1 for i in range(n)], np.int64)
        self.placement_R = np.array([model.jointPlacements[i + 1].rotation for i in range(n)])
        self.placement_p = np.array([model.jointPlacements[i + 1].translation for i in range(n)])
        self.gravity = np.array(model.gravity.linear, dtype=float)
        for i in range(n):
            joint = model.joints[i + 1]
            name = joint.shortname()
            if name in ALIGNED:
                self.kind[i], self.aligned[i] = ALIGNED[name]
                self.axis[i, self.aligned[i]] = 1.0
            elif name in UNALIGNED:
                self.kind[i] = UNALIGNED[name]
                self.axis[i] = joint.extract().axis
            else:
                self.supported = False
        ancestor = np.zeros((n, n), np.bool_)
        for i in range(n):
            j = i
            while j >= 0:
                ancestor[i, j] = True
                j = self.parent[j]
        self.ancestor = ancestor
        self.R, self.p = np.zeros((n, 3, 3)), np.zeros((n, 3))
        self.twists = np.zeros((4, n, 6))  # v, r, alpha, gamma
        self.J, self.M = np.zeros((n, n, 6)), np.zeros((n, n, 6))
        self.forces = np.zeros((3, 6, 10))  # F_SL, F_g, H of one link

    def arrays(self) -> tuple:
        return (self.kind, self.aligned, self.axis, self.parent, self.placement_R,
                self.placement_p, self.gravity, self.ancestor, self.R, self.p, self.twists,
                self.J, self.M, self.forces)


@njit(cache=True)
def _act_inv(R, p, m, out):
    """out = the motion m (parent frame) in the child frame of the placement (R, p):
    w' = R^T w, v' = R^T (v - p x w)."""
    w0, w1, w2 = m[3], m[4], m[5]
    l0 = m[0] - (p[1] * w2 - p[2] * w1)
    l1 = m[1] - (p[2] * w0 - p[0] * w2)
    l2 = m[2] - (p[0] * w1 - p[1] * w0)
    for k in range(3):
        out[k] = R[0, k] * l0 + R[1, k] * l1 + R[2, k] * l2
        out[3 + k] = R[0, k] * w0 + R[1, k] * w1 + R[2, k] * w2


@njit(cache=True)
def _cross_motion_axis(m, kind, axis, scale, out):
    """out += scale m x S for the joint's S = (0, axis) (revolute) or (axis, 0) (prismatic):
    (v, w) x (sl, sw) = (w x sl + v x sw, w x sw)."""
    a0, a1, a2 = axis[0] * scale, axis[1] * scale, axis[2] * scale
    if kind == REVOLUTE:  # sl = 0, sw = a
        out[0] += m[1] * a2 - m[2] * a1
        out[1] += m[2] * a0 - m[0] * a2
        out[2] += m[0] * a1 - m[1] * a0
        out[3] += m[4] * a2 - m[5] * a1
        out[4] += m[5] * a0 - m[3] * a2
        out[5] += m[3] * a1 - m[4] * a0
    else:  # sl = a, sw = 0
        out[0] += m[4] * a2 - m[5] * a1
        out[1] += m[5] * a0 - m[3] * a2
        out[2] += m[3] * a1 - m[4] * a0


@njit(cache=True)
def _linear_regressor(a, Y):
    """Y = A(a): the body regressor of I a (parameters m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz,
    Izz at the frame's origin): force m a_l + a_w x h, moment h x a_l + I_O a_w."""
    Y[:] = 0.0
    l0, l1, l2, w0, w1, w2 = a[0], a[1], a[2], a[3], a[4], a[5]
    Y[0, 0], Y[1, 0], Y[2, 0] = l0, l1, l2
    # force: S(a_w) h; moment: -S(a_l) h
    Y[0, 2], Y[0, 3] = -w2, w1
    Y[1, 1], Y[1, 3] = w2, -w0
    Y[2, 1], Y[2, 2] = -w1, w0
    Y[3, 2], Y[3, 3] = l2, -l1
    Y[4, 1], Y[4, 3] = -l2, l0
    Y[5, 1], Y[5, 2] = l1, -l0
    # moment: I_O a_w = L(a_w) (Ixx, Ixy, Iyy, Ixz, Iyz, Izz)
    Y[3, 4], Y[3, 5], Y[3, 7] = w0, w1, w2
    Y[4, 5], Y[4, 6], Y[4, 8] = w0, w1, w2
    Y[5, 7], Y[5, 8], Y[5, 9] = w0, w1, w2


@njit(cache=True)
def _add_polarised(v, r, Y):
    """Y += B(v, r), the body regressor of (v x* I r + r x* I v) / 2 for twists v = (vl, w),
    r = (rl, u): force c m + ((u w^T + w u^T) / 2 - (w . u) I) h with c = (w x rl + u x vl) / 2,
    moment -S(c) h + (S(w) L(u) + S(u) L(w)) / 2 I_O."""
    c0 = 0.5 * ((v[4] * r[2] - v[5] * r[1]) + (r[4] * v[2] - r[5] * v[1]))
    c1 = 0.5 * ((v[5] * r[0] - v[3] * r[2]) + (r[5] * v[0] - r[3] * v[2]))
    c2 = 0.5 * ((v[3] * r[1] - v[4] * r[0]) + (r[3] * v[1] - r[4] * v[0]))
    Y[0, 0] += c0
    Y[1, 0] += c1
    Y[2, 0] += c2
    w, u = v[3:6], r[3:6]
    wu = w[0] * u[0] + w[1] * u[1] + w[2] * u[2]
    for i in range(3):
        for k in range(3):
            Y[i, 1 + k] += 0.5 * (u[i] * w[k] + w[i] * u[k]) - (wu if i == k else 0.0)
    Y[3, 2] += c2
    Y[3, 3] -= c1
    Y[4, 1] -= c2
    Y[4, 3] += c0
    Y[5, 1] += c1
    Y[5, 2] -= c0
    # (S(w) L(u) + S(u) L(w)) / 2 on (Ixx, Ixy, Iyy, Ixz, Iyz, Izz): S(x) L(y) column by column
    for (x, y) in ((w, u), (u, w)):
        # L(y) columns: Ixx (y0, 0, 0), Ixy (y1, y0, 0), Iyy (0, y1, 0), Ixz (y2, 0, y0),
        # Iyz (0, y2, y1), Izz (0, 0, y2); S(x) z = x x z
        for col, z0, z1, z2 in ((4, y[0], 0.0, 0.0), (5, y[1], y[0], 0.0), (6, 0.0, y[1], 0.0),
                                (7, y[2], 0.0, y[0]), (8, 0.0, y[2], y[1]), (9, 0.0, 0.0, y[2])):
            Y[3, col] += 0.5 * (x[1] * z2 - x[2] * z1)
            Y[4, col] += 0.5 * (x[2] * z0 - x[0] * z2)
            Y[5, col] += 0.5 * (x[0] * z1 - x[1] * z0)


@njit(cache=True)
def tree_stack(q, dq, dq_r, ddq_r, kind, aligned, axis, parent, placement_R, placement_p,
               gravity, ancestor, R, p, twists, J, M, forces, standard):
    """The inertial columns (10 per link) of standard = (Y_SL, Yp, Yg) (3 x n x P) by the
    recursions of the module's docstring; the other columns are left as they are."""
    n = q.shape[0]
    v, r, alpha, gamma = twists[0], twists[1], twists[2], twists[3]
    F_sl, F_g, H = forces[0], forces[1], forces[2]
    for i in range(n):
        c, s = np.cos(q[i]), np.sin(q[i])
        k = parent[i]
        Rp, pp, a = placement_R[i], placement_p[i], axis[i]
        if kind[i] == REVOLUTE:  # R_i = Rp R_J(q), p_i = pp
            RJ00, RJ01, RJ02 = 1.0, 0.0, 0.0
            RJ10, RJ11, RJ12 = 0.0, 1.0, 0.0
            RJ20, RJ21, RJ22 = 0.0, 0.0, 1.0
            if aligned[i] == 0:
                RJ11, RJ12, RJ21, RJ22 = c, -s, s, c
            elif aligned[i] == 1:
                RJ00, RJ02, RJ20, RJ22 = c, s, -s, c
            elif aligned[i] == 2:
                RJ00, RJ01, RJ10, RJ11 = c, -s, s, c
            else:  # c I + s S(a) + (1 - c) a a^T
                t = 1.0 - c
                RJ00, RJ11, RJ22 = c + t * a[0] * a[0], c + t * a[1] * a[1], c + t * a[2] * a[2]
                RJ01, RJ10 = t * a[0] * a[1] - s * a[2], t * a[0] * a[1] + s * a[2]
                RJ02, RJ20 = t * a[0] * a[2] + s * a[1], t * a[0] * a[2] - s * a[1]
                RJ12, RJ21 = t * a[1] * a[2] - s * a[0], t * a[1] * a[2] + s * a[0]
            for row in range(3):
                R[i, row, 0] = Rp[row, 0] * RJ00 + Rp[row, 1] * RJ10 + Rp[row, 2] * RJ20
                R[i, row, 1] = Rp[row, 0] * RJ01 + Rp[row, 1] * RJ11 + Rp[row, 2] * RJ21
                R[i, row, 2] = Rp[row, 0] * RJ02 + Rp[row, 1] * RJ12 + Rp[row, 2] * RJ22
                p[i, row] = pp[row]
        else:  # R_i = Rp, p_i = pp + Rp a q
            for row in range(3):
                for col in range(3):
                    R[i, row, col] = Rp[row, col]
                p[i, row] = pp[row] + q[i] * (Rp[row, 0] * a[0] + Rp[row, 1] * a[1]
                                              + Rp[row, 2] * a[2])
        Ri, pi_ = R[i], p[i]
        if k >= 0:
            _act_inv(Ri, pi_, v[k], v[i])
            _act_inv(Ri, pi_, r[k], r[i])
            _act_inv(Ri, pi_, alpha[k], alpha[i])
            _act_inv(Ri, pi_, gamma[k], gamma[i])
        else:  # the base: at rest, accelerating at -gravity
            v[i, :] = 0.0
            r[i, :] = 0.0
            base = forces[0, 0, :6]  # -gravity as a motion, in F_sl's first row (set below)
            for d in range(3):
                base[d], base[3 + d] = -gravity[d], 0.0
            _act_inv(Ri, pi_, base, gamma[i])
            alpha[i, :] = gamma[i]
        off = 0 if kind[i] == REVOLUTE else -3  # S = (0, a) or (a, 0)
        for d in range(3):
            v[i, 3 + off + d] += a[d] * dq[i]
            r[i, 3 + off + d] += a[d] * dq_r[i]
            alpha[i, 3 + off + d] += a[d] * ddq_r[i]
        _cross_motion_axis(v[i], kind[i], a, 0.5 * dq_r[i], alpha[i])
        _cross_motion_axis(r[i], kind[i], a, 0.5 * dq[i], alpha[i])
        # the joints' motion vectors in this link's frame: j_li, m_li
        for l in range(n):
            if l == i or not ancestor[i, l]:
                continue
            _act_inv(Ri, pi_, J[k, l], J[i, l])
            _act_inv(Ri, pi_, M[k, l], M[i, l])
        J[i, i, :] = 0.0
        M[i, i, :] = 0.0
        for d in range(3):
            J[i, i, 3 + off + d] = a[d]
        _cross_motion_axis(v[i], kind[i], a, 1.0, M[i, i])
        _linear_regressor(alpha[i], F_sl)
        _add_polarised(v[i], r[i], F_sl)
        _linear_regressor(gamma[i], F_g)
        _linear_regressor(v[i], H)
        first = 10 * i
        for l in range(n):
            if not ancestor[i, l]:
                for col in range(10):
                    standard[0, l, first + col] = 0.0
                    standard[1, l, first + col] = 0.0
                    standard[2, l, first + col] = 0.0
                continue
            j, m = J[i, l], M[i, l]
            for col in range(10):
                y_sl, y_p, y_g = 0.0, 0.0, 0.0
                for d in range(6):
                    y_sl += j[d] * F_sl[d, col]
                    y_p += j[d] * H[d, col]
                    y_g += j[d] * F_g[d, col] - m[d] * H[d, col]
                standard[0, l, first + col] = y_sl
                standard[1, l, first + col] = y_p
                standard[2, l, first + col] = y_g
