"""Linear-in-the-parameters robot dynamics from the MJCF: the Slotine-Li regressor, base
parameters, the seeds' parameterisations and the acceleration-free filtered regressor W.

Standard parameters ``pi``: Pinocchio's ten inertial parameters of each joint's link
``[m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` (first moments and inertia at the joint frame;
bodies welded to the link included), then, where the model has them (or on every joint when
``friction`` asks for it), motor armature, viscous friction, Coulomb friction, joint springs and
fixed-tendon springs, so that

    M(q) q'' + C(q, q') q' + g(q) + D q' + Fc sign(q') + K (q - q0) + J_t^T k (L - L0) = tau.

Slotine-Li (report eq. 2.3, 2.7): ``Y(q, q', q_r', q_r'') pi = M q_r'' + C(q, q') q_r' + g + ...``
with the Christoffel C. Pinocchio's ``computeJointTorqueRegressor(q, v, a)`` is the regressor of
``M a + C(q, v) v + g``; the Christoffel form is bilinear and symmetric in its two velocities,
so ``C(q, v) w = Gamma(v, w) = [c(v + w) - c(v - w)] / 4`` with ``c(u) = C(q, u) u``
(Pinocchio leaves armature out of that regressor; ``crba`` and ``rnea`` include it).

Base parameters ``beta = B pi``: the identifiable combinations, found numerically from the
regressor stacked over random states (rank by QR with column pivoting, columns in the standard
order; a zero-valued parameter such as a link's off-axis centre of mass still counts). Each is
named after the standard parameters it groups, e.g. ``m_x + m_phi``, ``mx_q2 + 0.5 m_q3``.

Prediction model (report section 2.2, digest "W without accelerations"): with ``M q' = Yp pi``
(momentum) and ``tau = d/dt(M q') + Yg pi`` (``Yg pi = g - C^T q' + friction + springs``, since
``dM/dt = C + C^T``), the filter ``F = lambda_f / (p + lambda_f)`` gives ``F[tau] = W pi`` with
``W = lambda_f (Yp - F[Yp]) + F[Yg]``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable, Optional

import mujoco
import numpy as np
import pinocchio as pin
import scipy.linalg

from .robot_model import RobotModel

INERTIAL_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""Pinocchio's dynamic parameters of one link (``Inertia.toDynamicParameters``)."""

FRICTION_CHOICES = ("model", "none", "viscous", "coulomb", "viscous+coulomb")
"""``model``: friction columns where the MJCF declares damping/frictionloss; ``none``: no
friction columns; the others: those columns on every joint."""

PARAMETERISATIONS = ("base", "seed")
"""``base``: the base parameters of any model; ``seed``: a seed's parameters (TR-robot, XY-table)."""


# --------------------------------------------------------------------------------------------
# Structure: standard columns, base reduction, seed maps (computed once per model and options)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SeedMap:
    """A seed's parameters as linear functionals of the standard ones: ``a_i = sum c pi_name``."""

    names: tuple[str, ...]
    functionals: tuple[dict, ...]
    reference: str


def _tr_robot_map(robot: RobotModel) -> SeedMap:
    """Report eq. 3.1-3.4: a1 = m1 + m2 + m3, a2 = m2 + m3/2 = m x / l, a3 = m2 + m3/3 = Izz / l^2,
    the rod length l read from the MJCF (joint phi to the payload frame)."""
    if not robot.model.existFrame("payload"):
        raise ValueError(f"{robot.path.name}: the TR-robot's parameterisation needs a payload body")
    frame = robot.model.frames[robot.model.getFrameId("payload")]
    length = float(np.linalg.norm(frame.placement.translation))
    return SeedMap(
        names=("a1", "a2", "a3"),
        functionals=({"m_x": 1.0, "m_phi": 1.0}, {"mx_phi": 1.0 / length}, {"Izz_phi": 1.0 / length**2}),
        reference="report eq. 3.4 (TR-robot)",
    )


def _xy_table_map(robot: RobotModel) -> SeedMap:
    """Report eq. 4.2: a1, a2 the wheels' inertias, a3, a4 their Coulomb friction torques."""
    return SeedMap(
        names=("a1", "a2", "a3", "a4"),
        functionals=({"Izz_phi1": 1.0}, {"Izz_phi3": 1.0}, {"coulomb_phi1": 1.0}, {"coulomb_phi3": 1.0}),
        reference="report eq. 4.2 (rigid XY-table)",
    )


SEED_MAPS: dict[str, Callable[[RobotModel], SeedMap]] = {
    "tr_robot": _tr_robot_map,
    "xy_table": _xy_table_map,
}
"""Seed parameterisations by MJCF file stem."""


@dataclass(frozen=True)
class Columns:
    """The standard columns of a model: names and the joints of the non-inertial ones."""

    names: tuple[str, ...]
    n_inertial: int
    armature: np.ndarray  # joint per armature column
    viscous: np.ndarray
    coulomb: np.ndarray
    joint_springs: np.ndarray  # joint per joint-spring column
    spring_rest: np.ndarray  # q0 of each joint spring
    tendon_springs: tuple  # (joints, coefficients, rest length) per tendon-spring column


@dataclass(frozen=True)
class Structure:
    """Maps from the standard parameters pi to the base ones (beta = B pi) and to the law's."""

    independent: np.ndarray  # standard columns kept as base columns
    base_matrix: np.ndarray  # B (pb x P)
    base_names: tuple[str, ...]
    seed_to_base: Optional[np.ndarray]  # beta = E a (pb x ps); None: a = beta
    seed_from_base: Optional[np.ndarray]  # a = T beta (ps x pb)
    names: tuple[str, ...]
    reference: str


@lru_cache(maxsize=32)
def _columns(path: str, friction: str) -> Columns:
    if friction not in FRICTION_CHOICES:
        raise ValueError(f"friction {friction!r} is not one of {', '.join(FRICTION_CHOICES)}")
    robot = RobotModel(path, check=False)
    mj, n, joints = robot.mj_model, robot.n, robot.joint_names
    if np.any(mj.jnt_dofadr != np.arange(n)):
        raise ValueError("one degree of freedom per joint expected")
    none, every = np.zeros(0, int), np.arange(n)
    viscous = {"model": np.flatnonzero(mj.dof_damping > 0), "viscous": every,
               "viscous+coulomb": every}.get(friction, none)
    coulomb = {"model": np.flatnonzero(mj.dof_frictionloss > 0), "coulomb": every,
               "viscous+coulomb": every}.get(friction, none)
    armature = np.flatnonzero(robot.model.armature > 0)
    joint_springs = np.flatnonzero(mj.jnt_stiffness > 0)
    tendons, tendon_names = [], []
    for t in range(mj.ntendon):
        if mj.tendon_stiffness[t] <= 0:
            continue
        name, adr, num = mj.tendon(t).name, mj.tendon_adr[t], mj.tendon_num[t]
        if np.any(mj.wrap_type[adr:adr + num] != mujoco.mjtWrap.mjWRAP_JOINT):
            raise ValueError(f"tendon {name!r}: only fixed (joint) tendon springs are modelled")
        lo, hi = mj.tendon_lengthspring[t]
        if lo != hi:
            raise ValueError(f"tendon {name!r}: a spring dead band is not modelled")
        tendons.append((mj.wrap_objid[adr:adr + num].copy(), mj.wrap_prm[adr:adr + num].copy(), lo))
        tendon_names.append(name)
    names = [f"{p}_{joints[j]}" for j in range(n) for p in INERTIAL_NAMES]
    for kind, idx in (("armature", armature), ("viscous", viscous), ("coulomb", coulomb),
                      ("stiffness", joint_springs)):
        names += [f"{kind}_{joints[j]}" for j in idx]
    names += [f"stiffness_{t}" for t in tendon_names]
    return Columns(
        names=tuple(names), n_inertial=10 * n, armature=armature, viscous=viscous, coulomb=coulomb,
        joint_springs=joint_springs, spring_rest=mj.qpos_spring[mj.jnt_qposadr[joint_springs]].copy(),
        tendon_springs=tuple(tendons),
    )


def _term(coef: float, name: str, first: bool) -> str:
    text = name if abs(abs(coef) - 1) < 1e-9 else f"{abs(coef):.6g} {name}"
    if first:
        return text if coef > 0 else "-" + text
    return (" - " if coef < 0 else " + ") + text


def base_reduction(Y: np.ndarray, names, tol: float = 1e-9):
    """Base columns of the stacked regressor ``Y`` (rows: random states).

    The rank r comes from QR with column pivoting of the unit-norm columns; the r independent
    columns are then taken in the standard order (QR without pivoting, Gautier's method: a
    column is dependent when it lies in the span of the columns before it), so that a later
    link's parameters are regrouped onto an earlier link's, e.g. ``mx_q2 + 0.5 m_q3``.
    ``B`` solves ``Y = Y[:, independent] B``: the base parameters are ``beta = B pi``.
    Returns (independent, B, names of the base parameters)."""
    norms = np.linalg.norm(Y, axis=0)
    present = np.flatnonzero(norms > tol * norms.max())
    Yn = Y[:, present] / norms[present]
    R = scipy.linalg.qr(Yn, mode="r", pivoting=True)[0]
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > tol * diag[0]))
    R = scipy.linalg.qr(Yn, mode="r")[0]
    independent = present[np.abs(np.diag(R)) > np.sqrt(tol)]
    if len(independent) != rank:
        raise ValueError(f"base parameter reduction failed: rank {rank}, {len(independent)} "
                         "columns found independent in order")
    B, *_ = np.linalg.lstsq(Y[:, independent], Y, rcond=None)
    B[np.abs(B) < 1e-10] = 0.0
    residual = np.abs(Y[:, independent] @ B - Y).max() / np.abs(Y).max()
    if residual > 1e-8:
        raise ValueError(f"base parameter reduction failed (residual {residual:.3g})")
    base_names = []
    for i, lead in enumerate(independent):
        order = [lead] + [j for j in np.flatnonzero(B[i]) if j != lead]
        base_names.append("".join(_term(B[i, j], names[j], k == 0) for k, j in enumerate(order)))
    return independent, B, tuple(base_names)


@lru_cache(maxsize=32)
def _structure(path: str, friction: str, parameterisation: str, samples: int = 40, seed: int = 0) -> Structure:
    if parameterisation not in PARAMETERISATIONS:
        raise ValueError(f"parameterisation {parameterisation!r} is not one of {', '.join(PARAMETERISATIONS)}")
    robot = RobotModel(path, check=False)
    cols = _columns(path, friction)
    standard = StandardRegressor(robot, cols)
    rng = np.random.default_rng(seed)
    rows = [standard.slotine_li(*rng.uniform(-np.pi, np.pi, (4, robot.n))).copy() for _ in range(samples)]
    independent, B, base_names = base_reduction(np.vstack(rows), cols.names)
    if parameterisation == "base":
        return Structure(independent, B, base_names, None, None, base_names,
                         f"base parameters of {robot.path.name}")
    stem = robot.path.stem
    if stem not in SEED_MAPS:
        raise ValueError(f"no seed parameterisation for model {stem!r} (seeds have one for "
                         f"{', '.join(SEED_MAPS)}); use the base parameters")
    smap = SEED_MAPS[stem](robot)
    T_std = np.zeros((len(smap.names), len(cols.names)))
    for i, functional in enumerate(smap.functionals):
        for pname, coef in functional.items():
            if pname not in cols.names:
                raise ValueError(f"{smap.reference}: {smap.names[i]} needs the parameter {pname}, "
                                 f"which the regressor of {robot.path.name} with "
                                 f"friction={friction!r} lacks")
            T_std[i, cols.names.index(pname)] = coef
    T = np.linalg.lstsq(B.T, T_std.T, rcond=None)[0].T
    if np.abs(T @ B - T_std).max() > 1e-9 * np.abs(T_std).max():
        raise ValueError(f"{smap.reference}: not a function of the base parameters of {stem}")
    E = np.linalg.pinv(T)
    E[np.abs(E) < 1e-12] = 0.0
    return Structure(independent, B, base_names, E, T, smap.names, smap.reference)


# --------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------
class StandardRegressor:
    """Regressors of one robot in the standard parameters. Results live in ``self.stack``
    (3 x n x P: Y_SL, Yp, Yg), overwritten by the next call."""

    def __init__(self, robot: RobotModel, columns: Columns, coulomb_band: float = 0.0):
        self.robot, self.columns, self.coulomb_band = robot, columns, coulomb_band
        self._model, self._data = robot.model, robot.model.createData()
        n, P, ni = robot.n, len(columns.names), columns.n_inertial
        self.n = n
        self.stack = np.zeros((3, n, P))
        self._zero, self._vp, self._vm = np.zeros(n), np.zeros(n), np.zeros(n)
        self._tmp = np.zeros((n, ni))
        self._G = np.zeros((n, n, ni))
        self._G_rows = self._G.reshape(n, n * ni)
        self._Gw = np.zeros((n, ni))
        self._Gw_flat = self._Gw.reshape(-1)
        # rows q' + e_i/4 (i < n), then q' - e_i/4: c(q' + e_i/4) - c(q' - e_i/4) = Gamma(q', e_i)
        self._shifts = np.vstack([0.25 * np.eye(n), -0.25 * np.eye(n)])
        self._V = np.zeros((2 * n, n))
        self._pairs = tuple((self._V[i], self._V[n + i], self._G[i]) for i in range(n))
        self._inertial = tuple(Y[:, :ni] for Y in self.stack)  # Y, Yp, Yg: Pinocchio's columns
        # Armature, friction and joint-spring columns (after the inertial ones, in the order of
        # Columns.names) hold one value in their joint's row: the block of joints j0..j0+m-1
        # starting at column c0 is the strided view Y.flat[j0 P + c0 :: P + 1] (m values), whose
        # source is q_r'', q', sign(q') or q - q0 of those joints; a block of joints that are not
        # consecutive is written through flat indices. Armature enters Y and Yp (its momentum
        # term), the others Y and Yg. (Buffers of fixed place: the views stay valid.)
        c = columns
        self._Y_flat, self._Yp_flat, self._Yg_flat = (Y.reshape(-1) for Y in self.stack)
        copies = ([], [])  # (strided view, source kind, joints: None for all) into Y; Yp, Yg
        scatters = ([], [])  # (flat buffer, flat indices, source kind, joints) into Y; Yp, Yg
        c0 = ni
        for kind, joints in enumerate((c.armature, c.viscous, c.coulomb, c.joint_springs)):
            m = len(joints)
            if m == 0:
                continue
            # armature: its q_r'' column in Y, its q' column in Yp; the others: Y and Yg alike
            targets = ((self._Y_flat, kind), (self._Yp_flat, 1) if kind == 0 else (self._Yg_flat, kind))
            j0 = int(joints[0])
            if np.array_equal(joints, np.arange(j0, j0 + m)):
                start, stop = j0 * P + c0, j0 * P + c0 + (m - 1) * (P + 1) + 1
                part = None if m == n else slice(j0, j0 + m)
                for into, (buffer, source) in zip(copies, targets):
                    into.append((buffer[start:stop:P + 1], source, part))
            else:
                flat = joints * P + c0 + np.arange(m)
                for into, (buffer, source) in zip(scatters, targets):
                    into.append((buffer, flat, source, joints))
            c0 += m
        # slotine_li writes Y's columns, all() those of Y, Yp and Yg
        self._copies = {False: copies[0], True: copies[0] + copies[1]}
        self._scatters = {False: scatters[0], True: scatters[0] + scatters[1]}
        self._sign = np.zeros(n) if len(c.coulomb) else None
        self._spring = np.zeros(n) if len(c.joint_springs) else None
        self._q0 = np.zeros(n)
        self._q0[c.joint_springs] = c.spring_rest
        self._tendons = [(c0 + k, joints, coefs, rest)
                         for k, (joints, coefs, rest) in enumerate(c.tendon_springs)]
        self._regressor = pin.computeJointTorqueRegressor  # of M(q) a + C(q, v) v + g(q); no armature

    def _fill_passive(self, q, dq, ddq, both: bool) -> None:
        """Armature, friction and spring columns of Y; with ``both``, those of Yp (armature)
        and Yg (the others) as well."""
        if self._sign is not None:
            if self.coulomb_band > 0:  # linear ramp over |q'| < band instead of sign(q')
                np.divide(dq, self.coulomb_band, out=self._sign)
                np.clip(self._sign, -1.0, 1.0, out=self._sign)
            else:
                np.sign(dq, out=self._sign)
        if self._spring is not None:
            np.subtract(q, self._q0, out=self._spring)
        sources = (ddq, dq, self._sign, self._spring)
        for view, kind, joints in self._copies[both]:
            np.copyto(view, sources[kind] if joints is None else sources[kind][joints])
        for buffer, flat, kind, joints in self._scatters[both]:
            buffer[flat] = sources[kind][joints]
        if not self._tendons:
            return
        Y, Yg = self.stack[0], self.stack[2]
        for col, joints, coefs, rest in self._tendons:
            Y[joints, col] = coefs * (coefs @ q[joints] - rest)
            if both:
                Yg[joints, col] = Y[joints, col]

    def slotine_li(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Y_SL = Y(q, 0, q_r'') + Y(q, q' + q_r'/4, 0) - Y(q, q' - q_r'/4, 0) plus armature,
        friction and spring columns (3 Pinocchio evaluations; c(v + w) - c(v - w) = 4 Gamma(v, w)
        with w = q_r'/4); returns ``stack[0]``."""
        tmp, zero, vp, vm = self._tmp, self._zero, self._vp, self._vm
        regressor, model, data = self._regressor, self._model, self._data
        np.multiply(dq_r, 0.25, out=vm)
        np.add(dq, vm, out=vp)
        np.subtract(dq, vm, out=vm)
        np.subtract(regressor(model, data, q, vp, zero), regressor(model, data, q, vm, zero), out=tmp)
        np.add(regressor(model, data, q, zero, ddq_r), tmp, out=self._inertial[0])
        self._fill_passive(q, dq, ddq_r, both=False)
        return self.stack[0]

    def all(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """``stack`` = (Y_SL, Yp, Yg) from 2n + 3 Pinocchio evaluations: with
        G_i = Gamma(q', e_i) = c(q' + e_i/4) - c(q' - e_i/4), C(q, q') q_r' = sum_i q_r'_i G_i and
        (C^T q')_i = q' . G_i."""
        Y, Yp, Yg = self._inertial
        G, zero = self._G, self._zero
        regressor, model, data = self._regressor, self._model, self._data
        np.add(dq, self._shifts, out=self._V)
        for v_plus, v_minus, G_i in self._pairs:
            np.subtract(regressor(model, data, q, v_plus, zero),
                        regressor(model, data, q, v_minus, zero), out=G_i)
        gravity = regressor(model, data, q, zero, zero)
        np.matmul(dq_r, self._G_rows, out=self._Gw_flat)
        np.add(regressor(model, data, q, zero, ddq_r), self._Gw, out=Y)
        np.subtract(regressor(model, data, q, zero, dq), gravity, out=Yp)
        np.matmul(dq, G, out=self._tmp)
        np.subtract(gravity, self._tmp, out=Yg)
        self._fill_passive(q, dq, ddq_r, both=True)
        return self.stack

    def parameters(self) -> np.ndarray:
        """pi of the MJCF: inertias, armature, damping, frictionloss, stiffnesses."""
        c, mj, m = self.columns, self.robot.mj_model, self._model
        tendon_k = [mj.tendon_stiffness[t] for t in range(mj.ntendon) if mj.tendon_stiffness[t] > 0]
        return np.concatenate(
            [m.inertias[j].toDynamicParameters() for j in range(1, m.njoints)]
            + [m.armature[c.armature], mj.dof_damping[c.viscous], mj.dof_frictionloss[c.coulomb],
               mj.jnt_stiffness[c.joint_springs], tendon_k]
        )


class Regressor:
    """Regressors in the law's parameters ``a`` (base or a seed's): ``Y a`` is the torque of
    report eq. 2.7 for the MJCF robot. Returned arrays are buffers overwritten by the next call."""

    def __init__(self, robot: RobotModel, friction: str = "model", parameterisation: str = "base",
                 coulomb_band: float = 0.0):
        path = str(robot.path)
        self.standard = StandardRegressor(robot, _columns(path, friction), coulomb_band)
        self.structure = st = _structure(path, friction, parameterisation)
        self.n, self.p, self.names = robot.n, len(st.names), st.names
        # Y = Y_standard S: the base columns, then the seed map
        S = np.zeros((len(self.standard.columns.names), len(st.independent)))
        S[st.independent, np.arange(len(st.independent))] = 1.0
        self._S = S if st.seed_to_base is None else S @ st.seed_to_base
        self._stack = np.zeros((3, robot.n, self.p))
        self._flat_standard = self.standard.stack.reshape(3 * robot.n, -1)
        self._flat_stack = self._stack.reshape(3 * robot.n, self.p)

    @property
    def coulomb_band(self) -> float:
        return self.standard.coulomb_band

    @coulomb_band.setter
    def coulomb_band(self, value: float) -> None:
        self.standard.coulomb_band = value

    def slotine_li(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Y(q, q', q_r', q_r'') (n x p), report eq. 2.7."""
        return np.matmul(self.standard.slotine_li(q, dq, dq_r, ddq_r), self._S, out=self._stack[0])

    def all(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """(Y, Yp, Yg) stacked (3 x n x p): Slotine-Li, momentum ``Yp a = M q'`` and
        ``Yg a = tau - d/dt(M q')``."""
        self.standard.all(q, dq, dq_r, ddq_r)
        np.matmul(self._flat_standard, self._S, out=self._flat_stack)
        return self._stack

    def model_parameters(self) -> np.ndarray:
        """The parameters ``a`` of the MJCF file (tests and docs; never the controller's estimate)."""
        beta = self.structure.base_matrix @ self.standard.parameters()
        T = self.structure.seed_from_base
        return beta if T is None else T @ beta


def parameter_names(robot: RobotModel, friction: str = "model", parameterisation: str = "base") -> tuple[str, ...]:
    """Names of the law's parameters (their count is the length of a^, P0, Gamma, bounds)."""
    return _structure(str(robot.path), friction, parameterisation).names


# --------------------------------------------------------------------------------------------
# Prediction model
# --------------------------------------------------------------------------------------------
class FilteredRegressor:
    """``y = F[tau]`` and ``W = lambda_f (Yp - F[Yp]) + F[Yg] = lambda_f Yp + F[Yg - lambda_f Yp]``
    with ``F = lambda_f/(p + lambda_f)`` (report eq. 2.10-2.12), sampled at the period ``dt``.

    The applied effort is held over each period, so ``y`` is filtered exactly (zero-order hold):
    ``y+ = mu y + c u``; ``X = Yg - lambda_f Yp`` varies continuously and is filtered with a
    first-order (triangle) hold: ``Z+ = mu Z + b X_prev + (c - b) X``. The first sample starts the
    filters consistently from any state (``F[Yp] = Yp``, ``F[Yg] = 0``, ``y = 0``), so that
    ``W a = y`` holds from the start for the true ``a``.

    One step is one matrix product: the rows (Z, X_prev, Yp, Yg, U) of ``_inputs`` times the
    coefficients ``_mix`` give (Z+, X, W) at once. Each row is n p regressor values and n more
    columns, which carry y (in the Z row) and the effort u (in the U row, zero elsewhere), so
    that the same product gives y+ in the Z+ row.
    """

    def __init__(self, n: int, p: int, lambda_f: float, dt: float):
        self.dt = dt
        n_p = n * p
        self._inputs = np.zeros((5, n_p + n))  # Z = F[Yg - lambda_f Yp] | y, X_prev, Yp, Yg, 0 | u
        self._outputs = np.zeros((3, n_p + n))  # Z+ | y+, X, W
        self._Yp_in, self._Yg_in = (self._inputs[k, :n_p].reshape(n, p) for k in (2, 3))
        self._Z_in, self._X_prev_in = (self._inputs[k, :n_p].reshape(n, p) for k in (0, 1))
        self._y_in, self._u_in = self._inputs[0, n_p:], self._inputs[4, n_p:]
        self._state_in, self._state_out = self._inputs[:2], self._outputs[:2]
        self.W = self._outputs[2, :n_p].reshape(n, p)
        self.y = self._outputs[0, n_p:]
        self._mix = np.zeros((3, 5))
        self.set_bandwidth(lambda_f)
        self.reset()

    def set_bandwidth(self, lambda_f: float) -> None:
        h = lambda_f * self.dt
        self.lambda_f = lambda_f
        self._mu = np.exp(-h)
        self._c = -np.expm1(-h)  # weight of a held input
        self._b = (self._c - self._mu * h) / h  # triangle hold: weight of the previous sample
        mu, b, c, d = self._mu, self._b, self._c, self._c - self._b
        self._mix[:] = [[mu, b, -d * lambda_f, d, c],  # Z+ = mu Z + b X_prev + d X; y+ = mu y + c u
                        [0.0, 0.0, -lambda_f, 1.0, 0.0],  # X = Yg - lambda_f Yp
                        [mu, b, lambda_f - d * lambda_f, d, 0.0]]  # W = lambda_f Yp + Z+

    def reset(self) -> None:
        self._started = False
        self._inputs[:] = 0.0
        self._outputs[:] = 0.0

    def update(self, Yp: np.ndarray, Yg: np.ndarray, applied_effort: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(W, y) at this sample from Yp, Yg at this sample and the effort held since the last."""
        np.copyto(self._Yp_in, Yp)
        np.copyto(self._Yg_in, Yg)
        if not self._started:  # Z = -lambda_f Yp, X_prev = X, so that W = 0 and Z+ = Z; y = 0
            np.multiply(Yp, -self.lambda_f, out=self._Z_in)
            np.add(self._Z_in, Yg, out=self._X_prev_in)
            self._started = True
            return self.W, self.y
        np.copyto(self._u_in, applied_effort)
        np.matmul(self._mix, self._inputs, out=self._outputs)
        np.copyto(self._state_in, self._state_out)  # Z+ | y+, X become Z | y, X_prev
        return self.W, self.y

    def save(self, out: np.ndarray) -> bool:
        """The filters' state (Z | y and X_prev) copied into ``out`` (shape ``state_shape``);
        returns whether the filters have started: with ``restore``, a law's failed step is
        undone (the other rows of the update are rewritten at every sample)."""
        np.copyto(out, self._state_in)
        return self._started

    def restore(self, saved: np.ndarray, started: bool) -> None:
        """The filters back to a state from ``save``."""
        np.copyto(self._state_in, saved)
        self._started = started

    @property
    def state_shape(self) -> tuple[int, int]:
        return self._state_in.shape
