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

from . import kernels, tree_regressor
from msgs_schema.robot_descriptions import RobotDescription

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
def _columns(description: RobotDescription, friction: str) -> Columns:
    if friction not in FRICTION_CHOICES:
        raise ValueError(f"friction {friction!r} is not one of {', '.join(FRICTION_CHOICES)}")
    robot = RobotModel(description, check=False)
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
    import scipy.linalg  # here: what imports the regressor need not load scipy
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
def _structure(description: RobotDescription, friction: str, parameterisation: str, samples: int = 40,
               seed: int = 0) -> Structure:
    if parameterisation not in PARAMETERISATIONS:
        raise ValueError(f"parameterisation {parameterisation!r} is not one of {', '.join(PARAMETERISATIONS)}")
    robot = RobotModel(description, check=False)
    cols = _columns(description, friction)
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
    (3 x n x P: Y_SL, Yp, Yg), overwritten by the next call.

    Pinocchio gives the inertial columns (2n + 3 regressor evaluations for the three, 3 for
    Y_SL alone); one compiled kernel (``kernels.all_columns``, ``kernels.slotine_li_columns``)
    combines them and writes the passive columns, optionally mapped straight onto a law's
    parameters (``law_map``: the sparse S of ``Regressor``)."""

    def __init__(self, robot: RobotModel, columns: Columns, coulomb_band: float = 0.0):
        self.robot, self.columns, self.coulomb_band = robot, columns, coulomb_band
        self._model, self._data = robot.model, robot.model.createData()
        n, P = robot.n, len(columns.names)
        self.n = n
        self.stack = np.zeros((3, n, P))
        self._zero = np.zeros(n)
        # rows q' + e_i/4 (i < n), then q' - e_i/4 (kernels.velocity_shifts):
        # Y(q, q' + e_i/4, 0) - Y(q, q' - e_i/4, 0) = Gamma(q', e_i); for Y_SL alone the two
        # rows q' +- q_r'/4
        self.velocities = np.zeros((2 * n, n))
        self._velocity_rows = tuple(self.velocities)
        self._pair = np.zeros((2, n))
        self._christoffel = np.zeros((n, n, columns.n_inertial))  # Gamma(q', e_k), all's work
        # the passive columns after the inertial ones, in the order of Columns.names
        c = columns
        groups = ((kernels.ARMATURE, c.armature), (kernels.VISCOUS, c.viscous),
                  (kernels.COULOMB, c.coulomb), (kernels.JOINT_SPRING, c.joint_springs))
        self._kinds = np.concatenate([np.full(len(j), kind, np.int64) for kind, j in groups])
        self._joints = np.concatenate([np.asarray(j, np.int64) for _, j in groups])
        self._rest = np.concatenate([np.zeros(len(self._joints) - len(c.joint_springs)),
                                     np.asarray(c.spring_rest, float)])
        self._tendon_coef = np.zeros((len(c.tendon_springs), n))
        self._tendon_rest = np.zeros(len(c.tendon_springs))
        for t, (joints, coefs, rest) in enumerate(c.tendon_springs):
            self._tendon_coef[t, joints] = coefs
            self._tendon_rest[t] = rest
        self._no_map = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))
        self._regressor = pin.computeJointTorqueRegressor  # of M(q) a + C(q, v) v + g(q); no armature
        # a tree of 1-DOF revolute/prismatic joints: the inertial columns of ``all`` in one
        # compiled pass (tree_regressor), else from 2n + 3 Pinocchio evaluations
        tree = tree_regressor.TreeModel(self._model)
        self._tree = tree.arrays() if tree.supported else None

    def slotine_li(self, q, dq, dq_r, ddq_r, law_map=None, out=None) -> np.ndarray:
        """Y_SL = Y(q, 0, q_r'') + Y(q, q' + q_r'/4, 0) - Y(q, q' - q_r'/4, 0) plus armature,
        friction and spring columns (3 Pinocchio evaluations; c(v + w) - c(v - w) = 4 Gamma(v, w)
        with w = q_r'/4); returns ``stack[0]`` (or ``out[0]``, Y_SL S, given ``law_map``)."""
        regressor, model, data, zero, pair = self._regressor, self._model, self._data, self._zero, self._pair
        kernels.quarter_shifts(dq, dq_r, pair)
        S_ptr, S_index, S_value = law_map or self._no_map
        kernels.slotine_li_columns(
            regressor(model, data, q, zero, ddq_r), regressor(model, data, q, pair[0], zero),
            regressor(model, data, q, pair[1], zero), q, dq, ddq_r, self.coulomb_band,
            self._kinds, self._joints, self._rest, self._tendon_coef, self._tendon_rest,
            self.stack, S_ptr, S_index, S_value, self.stack if out is None else out)
        return self.stack[0] if out is None else out[0]

    def all(self, q, dq, dq_r, ddq_r, law_map=None, out=None, shifted=False) -> np.ndarray:
        """``stack`` = (Y_SL, Yp, Yg): on a tree of 1-DOF joints in one compiled pass
        (``tree_regressor.tree_stack``, equal to the following to rounding), else from 2n + 3
        Pinocchio evaluations: with
        G_i = Gamma(q', e_i) = c(q' + e_i/4) - c(q' - e_i/4), C(q, q') q_r' = sum_i q_r'_i G_i,
        (C^T q')_i = q' . G_i and the momentum regressor Yp = Y(q, 0, q') - Y(q, 0, 0) (``out``
        = stack S, given ``law_map``). ``shifted``: the caller's kernel has already written the
        velocities q' +- e_i/4 of this q' into ``velocities`` (``kernels.velocity_shifts``)."""
        S_ptr, S_index, S_value = law_map or self._no_map
        if self._tree is not None:
            tree_regressor.tree_stack(q, dq, dq_r, ddq_r, *self._tree, self.stack)
            kernels.passive_and_law_columns(
                q, dq, ddq_r, self.coulomb_band, self._kinds, self._joints, self._rest,
                self._tendon_coef, self._tendon_rest, self.stack, S_ptr, S_index, S_value,
                self.stack if out is None else out)
            return self.stack if out is None else out
        regressor, model, data, zero = self._regressor, self._model, self._data, self._zero
        if not shifted:
            kernels.velocity_shifts(dq, self.velocities)
        Y_shifted = tuple([regressor(model, data, q, v, zero) for v in self._velocity_rows])
        kernels.all_columns(
            Y_shifted, regressor(model, data, q, zero, zero), regressor(model, data, q, zero, ddq_r),
            regressor(model, data, q, zero, dq), q, dq, dq_r, ddq_r, self.coulomb_band,
            self._kinds, self._joints, self._rest, self._tendon_coef, self._tendon_rest,
            self.stack, S_ptr, S_index, S_value, self.stack if out is None else out,
            self._christoffel)
        return self.stack if out is None else out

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
        self.standard = StandardRegressor(robot, _columns(robot.description, friction), coulomb_band)
        self.structure = st = _structure(robot.description, friction, parameterisation)
        self.n, self.p, self.names = robot.n, len(st.names), st.names
        # Y = Y_standard S: the base columns, then the seed map; S sparse by columns
        S = np.zeros((len(self.standard.columns.names), len(st.independent)))
        S[st.independent, np.arange(len(st.independent))] = 1.0
        S = S if st.seed_to_base is None else S @ st.seed_to_base
        self._S = S
        nonzero = [np.flatnonzero(S[:, j]) for j in range(self.p)]
        self._law_map = (np.cumsum([0] + [len(k) for k in nonzero]).astype(np.int64),
                         np.concatenate(nonzero).astype(np.int64),
                         np.concatenate([S[k, j] for j, k in enumerate(nonzero)]))
        self._stack = np.zeros((3, robot.n, self.p))

    @property
    def coulomb_band(self) -> float:
        return self.standard.coulomb_band

    @coulomb_band.setter
    def coulomb_band(self, value: float) -> None:
        self.standard.coulomb_band = value

    def slotine_li(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Y(q, q', q_r', q_r'') (n x p), report eq. 2.7."""
        return self.standard.slotine_li(q, dq, dq_r, ddq_r, self._law_map, self._stack)

    def all(self, q, dq, dq_r, ddq_r, shifted=False) -> np.ndarray:
        """(Y, Yp, Yg) stacked (3 x n x p): Slotine-Li, momentum ``Yp a = M q'`` and
        ``Yg a = tau - d/dt(M q')``; ``shifted``: ``velocities`` already holds q' +- e_i/4 (a
        law's step kernel writes them with its errors)."""
        return self.standard.all(q, dq, dq_r, ddq_r, self._law_map, self._stack, shifted)

    @property
    def velocities(self) -> np.ndarray:
        """The 2n x n velocities q' +- e_i/4 of ``all``'s shifted evaluations."""
        return self.standard.velocities

    def model_parameters(self) -> np.ndarray:
        """The parameters ``a`` of the MJCF file (tests and docs; never the controller's estimate)."""
        beta = self.structure.base_matrix @ self.standard.parameters()
        T = self.structure.seed_from_base
        return beta if T is None else T @ beta


def parameter_names(robot: RobotModel, friction: str = "model", parameterisation: str = "base") -> tuple[str, ...]:
    """Names of the law's parameters (their count is the length of a^, P0, Gamma, bounds)."""
    return _structure(robot.description, friction, parameterisation).names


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
    ``W a = y`` holds from the start for the true ``a``. One step is one compiled kernel
    (``kernels.filter_step``), which a law's step kernel also calls on the state here: ``Z``,
    ``X_prev``, ``y``, ``W``, ``started`` and the coefficients ``lambda_f, mu, b, c``.
    """

    def __init__(self, n: int, p: int, lambda_f: float, dt: float):
        self.dt = dt
        self.W, self.y = np.zeros((n, p)), np.zeros(n)
        self.Z, self.X_prev = np.zeros((n, p)), np.zeros((n, p))
        self.set_bandwidth(lambda_f)
        self.reset()

    def set_bandwidth(self, lambda_f: float) -> None:
        h = lambda_f * self.dt
        self.lambda_f = lambda_f
        self.mu = np.exp(-h)
        self.c = -np.expm1(-h)  # weight of a held input
        self.b = (self.c - self.mu * h) / h  # triangle hold: weight of the previous sample

    def reset(self) -> None:
        self.started = False
        for state in (self.W, self.y, self.Z, self.X_prev):
            state[:] = 0.0

    def update(self, Yp: np.ndarray, Yg: np.ndarray, applied_effort: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(W, y) at this sample from Yp, Yg at this sample and the effort held since the last."""
        kernels.filter_step(Yp, Yg, applied_effort, self.lambda_f, self.mu, self.b, self.c,
                            self.started, self.Z, self.X_prev, self.y, self.W)
        self.started = True
        return self.W, self.y

    def save(self, out: np.ndarray) -> bool:
        """The filters' state (Z, X_prev, y, W, flattened) copied into ``out`` (shape
        ``state_shape``); returns whether the filters have started. With ``restore``, the
        state can be put back (a law's step kernel is transactional by itself)."""
        n_p = self.Z.size
        out[:n_p], out[n_p:2 * n_p] = self.Z.reshape(-1), self.X_prev.reshape(-1)
        out[2 * n_p:2 * n_p + self.y.size], out[2 * n_p + self.y.size:] = self.y, self.W.reshape(-1)
        return self.started

    def restore(self, saved: np.ndarray, started: bool) -> None:
        """The filters back to a state from ``save``."""
        n_p, n = self.Z.size, self.y.size
        self.Z.reshape(-1)[:], self.X_prev.reshape(-1)[:] = saved[:n_p], saved[n_p:2 * n_p]
        self.y[:], self.W.reshape(-1)[:] = saved[2 * n_p:2 * n_p + n], saved[2 * n_p + n:]
        self.started = started

    @property
    def state_shape(self) -> tuple[int]:
        return (3 * self.Z.size + self.y.size,)
