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
so ``C(q, v) w = Gamma(v, w) = [c(v + w) - c(v - w)] / 4`` with ``c(u) = C(q, u) u``.

Base parameters ``beta = B pi``: the identifiable combinations, found numerically by QR with
column pivoting of the regressor stacked over random states (a zero-valued parameter such as a
link's off-axis centre of mass still counts). Each is named after the standard parameters it
groups, e.g. ``m_x + m_phi``.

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
class Structure:
    """Columns of the standard regressor and the maps to base and seed parameters."""

    standard_names: tuple[str, ...]
    n_inertial: int
    armature: np.ndarray  # joint index per armature column
    viscous: np.ndarray
    coulomb: np.ndarray
    joint_springs: np.ndarray  # joint index per joint-spring column
    tendon_springs: tuple  # (joint indices, coefficients, rest length) per tendon column
    independent: np.ndarray  # standard columns kept as the base columns
    base_matrix: np.ndarray  # beta = B pi  (pb x P)
    base_names: tuple[str, ...]
    seed_to_base: Optional[np.ndarray]  # beta = E a (pb x ps), None for base parameters
    seed_from_base: Optional[np.ndarray]  # a = T beta (ps x pb)
    names: tuple[str, ...]
    reference: str

    @property
    def size(self) -> int:
        return len(self.names)


def _columns(robot: RobotModel, friction: str):
    """Names and joint indices of the standard columns of ``robot``."""
    if friction not in FRICTION_CHOICES:
        raise ValueError(f"friction {friction!r} is not one of {', '.join(FRICTION_CHOICES)}")
    mj = robot.mj_model
    n = robot.n
    joints = robot.joint_names
    names = [f"{p}_{joints[j]}" for j in range(n) for p in INERTIAL_NAMES]
    armature = np.flatnonzero(robot.model.armature > 0)
    everywhere = np.arange(n)
    viscous = {
        "model": np.flatnonzero(mj.dof_damping > 0), "viscous": everywhere,
        "viscous+coulomb": everywhere,
    }.get(friction, np.zeros(0, int))
    coulomb = {
        "model": np.flatnonzero(mj.dof_frictionloss > 0), "coulomb": everywhere,
        "viscous+coulomb": everywhere,
    }.get(friction, np.zeros(0, int))
    joint_springs = np.flatnonzero(mj.jnt_stiffness > 0)
    if np.any(mj.jnt_dofadr != np.arange(n)):
        raise ValueError("one degree of freedom per joint expected")
    tendons = []
    for t in range(mj.ntendon):
        if mj.tendon_stiffness[t] <= 0:
            continue
        adr, num = mj.tendon_adr[t], mj.tendon_num[t]
        if np.any(mj.wrap_type[adr:adr + num] != mujoco.mjtWrap.mjWRAP_JOINT):
            raise ValueError(f"tendon {mj.tendon(t).name!r}: only fixed (joint) tendon springs are modelled")
        lo, hi = mj.tendon_lengthspring[t]
        if lo != hi:
            raise ValueError(f"tendon {mj.tendon(t).name!r}: a spring dead band is not modelled")
        tendons.append((mj.wrap_objid[adr:adr + num].copy(), mj.wrap_prm[adr:adr + num].copy(), lo,
                        mj.tendon(t).name))
    names += [f"armature_{joints[j]}" for j in armature]
    names += [f"viscous_{joints[j]}" for j in viscous]
    names += [f"coulomb_{joints[j]}" for j in coulomb]
    names += [f"stiffness_{joints[j]}" for j in joint_springs]
    names += [f"stiffness_{t[3]}" for t in tendons]
    return names, armature, viscous, coulomb, joint_springs, tuple(t[:3] for t in tendons)


def _term_name(coef: float, name: str, first: bool) -> str:
    sign = "-" if coef < 0 else "+"
    mag = abs(coef)
    text = name if abs(mag - 1) < 1e-9 else f"{mag:.6g} {name}"
    if first:
        return text if coef > 0 else f"-{text}"
    return f" {sign} {text}"


def _base_reduction(Y: np.ndarray, names: list[str], tol: float = 1e-9):
    """Independent columns of the stacked regressor ``Y`` (QR with column pivoting on unit-norm
    columns) and ``B`` with ``Y pi = Y[:, independent] B pi``."""
    norms = np.linalg.norm(Y, axis=0)
    present = np.flatnonzero(norms > tol * norms.max())
    Yn = Y[:, present] / norms[present]
    _, R, piv = scipy.linalg.qr(Yn, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > tol * diag[0]))
    independent = np.sort(present[piv[:rank]])
    K, *_ = np.linalg.lstsq(Y[:, independent], Y, rcond=None)
    K[np.abs(K) < 1e-10] = 0.0
    residual = np.abs(Y[:, independent] @ K - Y).max() / np.abs(Y).max()
    if residual > 1e-8:
        raise ValueError(f"base parameter reduction failed (residual {residual:.3g})")
    base_names = []
    for i in range(rank):
        terms = [j for j in np.flatnonzero(K[i]) if True]
        lead = independent[i]
        ordered = [lead] + [j for j in terms if j != lead]
        text = "".join(_term_name(K[i, j], names[j], k == 0) for k, j in enumerate(ordered))
        base_names.append(text)
    return independent, K, tuple(base_names)


@lru_cache(maxsize=32)
def _structure(path: str, friction: str, parameterisation: str, samples: int, seed: int) -> Structure:
    robot = RobotModel(path, check=False)
    names, armature, viscous, coulomb, joint_springs, tendons = _columns(robot, friction)
    probe = Regressor.__new__(Regressor)
    probe._bind(robot, _PartialStructure(names, 10 * robot.n, armature, viscous, coulomb,
                                          joint_springs, tendons), coulomb_band=0.0)
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(samples):
        q, v, a = (rng.uniform(-np.pi, np.pi, robot.n) for _ in range(3))
        rows.append(probe.standard(q, v, v, a).copy())
    independent, B, base_names = _base_reduction(np.vstack(rows), names)
    E = T = None
    out_names, reference = base_names, "base parameters of " + robot.path.name
    if parameterisation == "seed":
        stem = robot.path.stem
        if stem not in SEED_MAPS:
            raise ValueError(
                f"no seed parameterisation for model {stem!r} (seeds: {', '.join(SEED_MAPS)}); "
                "use the base parameters"
            )
        smap = SEED_MAPS[stem](robot)
        T_std = np.zeros((len(smap.names), len(names)))
        for i, functional in enumerate(smap.functionals):
            for pname, coef in functional.items():
                T_std[i, names.index(pname)] = coef
        T, *_ = np.linalg.lstsq(B.T, T_std.T, rcond=None)
        T = T.T
        if np.abs(T @ B - T_std).max() > 1e-9 * max(1.0, np.abs(T_std).max()):
            raise ValueError(f"{smap.reference}: not a function of the base parameters of {stem}")
        E = np.linalg.pinv(T)
        E[np.abs(E) < 1e-12] = 0.0
        out_names, reference = smap.names, smap.reference
    elif parameterisation != "base":
        raise ValueError(f"parameterisation {parameterisation!r} is not one of {', '.join(PARAMETERISATIONS)}")
    return Structure(
        standard_names=tuple(names), n_inertial=10 * robot.n, armature=armature, viscous=viscous,
        coulomb=coulomb, joint_springs=joint_springs, tendon_springs=tendons,
        independent=independent, base_matrix=B, base_names=base_names, seed_to_base=E,
        seed_from_base=T, names=tuple(out_names), reference=reference,
    )


@dataclass(frozen=True)
class _PartialStructure:
    """The column layout alone (used while the base reduction is being computed)."""

    standard_names: list
    n_inertial: int
    armature: np.ndarray
    viscous: np.ndarray
    coulomb: np.ndarray
    joint_springs: np.ndarray
    tendon_springs: tuple


def structure(robot: RobotModel, friction: str = "model", parameterisation: str = "base") -> Structure:
    """The (cached) regressor structure of ``robot`` with these options."""
    return _structure(str(robot.path), friction, parameterisation, 40, 0)


# --------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------
class Regressor:
    """Regressors of one robot in its chosen parameters ``a`` (base or seed): ``Y a`` is the
    torque of report eq. 2.7. Returned arrays are internal buffers, overwritten by the next call."""

    def __init__(
        self,
        robot: RobotModel,
        friction: str = "model",
        parameterisation: str = "base",
        coulomb_band: float = 0.0,
    ):
        self._bind(robot, structure(robot, friction, parameterisation), coulomb_band)

    def _bind(self, robot: RobotModel, st, coulomb_band: float) -> None:
        self.robot = robot
        self.structure = st
        self.coulomb_band = coulomb_band
        self._model, self._data = robot.model, robot.model.createData()
        n = self.n = robot.n
        P = self._P = len(st.standard_names)
        ni = st.n_inertial
        self._zero = np.zeros(n)
        self._vp, self._vm = np.zeros(n), np.zeros(n)
        self._full = np.zeros((n, P))
        self._full_p = np.zeros((n, P))
        self._full_g = np.zeros((n, P))
        self._tmp = np.zeros((n, ni))
        self._G = np.zeros((n, n, ni))
        self._sign = np.zeros(n)
        if isinstance(st, Structure):
            pb = len(st.independent)
            self.p = st.size
            self.names = st.names
            self._base = np.zeros((n, pb))
            self._Y, self._Yp, self._Yg = (np.zeros((n, self.p)) for _ in range(3))

    # -- standard regressors -----------------------------------------------------------------
    def _torque_regressor(self, q, v, a) -> np.ndarray:
        return pin.computeJointTorqueRegressor(self._model, self._data, q, v, a)

    def _friction_and_springs(self, out: np.ndarray, q: np.ndarray, dq: np.ndarray) -> None:
        """Viscous, Coulomb and spring columns of ``out`` at (q, q')."""
        st = self.structure
        col = st.n_inertial + len(st.armature)
        for joints, values in ((st.viscous, dq), (st.coulomb, self._coulomb(dq))):
            out[joints, col + np.arange(len(joints))] = values[joints]
            col += len(joints)
        js = st.joint_springs
        if len(js):
            q0 = self.robot.mj_model.qpos_spring[self.robot.mj_model.jnt_qposadr[js]]
            out[js, col + np.arange(len(js))] = q[js] - q0
            col += len(js)
        for joints, coefs, rest in st.tendon_springs:
            out[joints, col] = coefs * (coefs @ q[joints] - rest)
            col += 1

    def _coulomb(self, dq: np.ndarray) -> np.ndarray:
        """sign(q'), or its linear saturation over the band |q'| < coulomb_band."""
        if self.coulomb_band > 0:
            np.clip(dq / self.coulomb_band, -1.0, 1.0, out=self._sign)
        else:
            np.sign(dq, out=self._sign)
        return self._sign

    def standard(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Slotine-Li regressor in the standard parameters (n x P)."""
        st, Y, ni = self.structure, self._full, self.structure.n_inertial
        vp, vm = self._vp, self._vm
        np.add(dq, dq_r, out=vp)
        np.subtract(dq, dq_r, out=vm)
        np.subtract(self._torque_regressor(q, vp, self._zero), self._torque_regressor(q, vm, self._zero),
                    out=self._tmp)
        self._tmp *= 0.25
        np.add(self._torque_regressor(q, self._zero, ddq_r), self._tmp, out=Y[:, :ni])
        arm = st.armature
        Y[arm, ni + np.arange(len(arm))] = ddq_r[arm]
        self._friction_and_springs(Y, q, dq)
        return Y

    def _standard_all(self, q, dq, dq_r, ddq_r):
        """Slotine-Li, momentum and acceleration-free regressors in the standard parameters,
        sharing the 2n + 3 Pinocchio evaluations."""
        st, n, ni = self.structure, self.n, self.structure.n_inertial
        Y, Yp, Yg, G = self._full, self._full_p, self._full_g, self._G
        vp, vm = self._vp, self._vm
        for i in range(n):
            vp[:] = dq
            vm[:] = dq
            vp[i] += 1.0
            vm[i] -= 1.0
            np.subtract(self._torque_regressor(q, vp, self._zero),
                        self._torque_regressor(q, vm, self._zero), out=G[i])
        G *= 0.25  # G[i] = Gamma(q', e_i): the Christoffel form's regressor
        gravity = self._torque_regressor(q, self._zero, self._zero)
        # Y_SL: M q_r'' + g + sum_i q_r'_i Gamma(q', e_i)
        np.subtract(self._torque_regressor(q, self._zero, ddq_r), 0.0, out=Y[:, :ni])
        Y[:, :ni] += np.tensordot(dq_r, G, axes=1)
        # Yp: M q'
        np.subtract(self._torque_regressor(q, self._zero, dq), gravity, out=Yp[:, :ni])
        # Yg: g - C^T q', (C^T q')_i = q' . Gamma(q', e_i)
        np.subtract(gravity, np.einsum("j,ijk->ik", dq, G), out=Yg[:, :ni])
        arm = st.armature
        cols = ni + np.arange(len(arm))
        Y[arm, cols] = ddq_r[arm]
        Yp[arm, cols] = dq[arm]
        self._friction_and_springs(Y, q, dq)
        self._friction_and_springs(Yg, q, dq)
        return Y, Yp, Yg

    def _reduce(self, full: np.ndarray, out: np.ndarray) -> np.ndarray:
        st = self.structure
        if st.seed_to_base is None:
            return np.take(full, st.independent, axis=1, out=out)
        np.take(full, st.independent, axis=1, out=self._base)
        return np.matmul(self._base, st.seed_to_base, out=out)

    # -- in the law's parameters -------------------------------------------------------------
    def slotine_li(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Y(q, q', q_r', q_r'') (n x p), report eq. 2.7."""
        return self._reduce(self.standard(q, dq, dq_r, ddq_r), self._Y)

    def all(self, q, dq, dq_r, ddq_r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Y, Yp, Yg): Slotine-Li, momentum ``Yp a = M q'`` and ``Yg a = tau - d/dt(M q')``."""
        Y, Yp, Yg = self._standard_all(q, dq, dq_r, ddq_r)
        return self._reduce(Y, self._Y), self._reduce(Yp, self._Yp), self._reduce(Yg, self._Yg)

    # -- parameters of the model file (tests, documentation: never the controller's estimate) --
    def standard_parameters(self) -> np.ndarray:
        """pi of the MJCF: inertias, armature, damping, frictionloss, stiffnesses."""
        st, mj = self.structure, self.robot.mj_model
        inertial = [self._model.inertias[j].toDynamicParameters() for j in range(1, self._model.njoints)]
        stiff_t = [mj.tendon_stiffness[t] for t in range(mj.ntendon) if mj.tendon_stiffness[t] > 0]
        return np.concatenate(
            inertial + [self._model.armature[st.armature], mj.dof_damping[st.viscous],
                        mj.dof_frictionloss[st.coulomb], mj.jnt_stiffness[st.joint_springs], stiff_t]
        )

    def model_parameters(self) -> np.ndarray:
        """The law's parameters ``a`` of the MJCF (base or seed)."""
        beta = self.structure.base_matrix @ self.standard_parameters()
        T = self.structure.seed_from_base
        return beta if T is None else T @ beta


# --------------------------------------------------------------------------------------------
# Prediction model
# --------------------------------------------------------------------------------------------
class FilteredRegressor:
    """``y = F[tau]`` and ``W = lambda_f (Yp - F[Yp]) + F[Yg]`` with ``F = lambda_f/(p + lambda_f)``
    (report eq. 2.10-2.12), sampled at the control period ``dt``.

    The applied effort is held over each period, so ``y`` is filtered exactly (zero-order hold);
    ``Yp`` and ``Yg`` vary continuously and are filtered with a first-order (triangle) hold. The
    first sample starts the filters consistently from any state: ``F[Yp] = Yp``, ``F[Yg] = 0``,
    ``y = 0``, so that ``W a = y`` holds from the start for the true ``a``.
    """

    def __init__(self, n: int, p: int, lambda_f: float, dt: float):
        self.dt = dt
        self.W = np.zeros((n, p))
        self.y = np.zeros(n)
        self._Fp, self._Fg = np.zeros((n, p)), np.zeros((n, p))
        self._Yp_prev, self._Yg_prev = np.zeros((n, p)), np.zeros((n, p))
        self._tmp = np.zeros((n, p))
        self.set_bandwidth(lambda_f)
        self.reset()

    def set_bandwidth(self, lambda_f: float) -> None:
        h = lambda_f * self.dt
        self.lambda_f = lambda_f
        self._mu = np.exp(-h)
        self._c = 1.0 - self._mu  # weight of a held input
        self._b = (1.0 - self._mu * (1.0 + h)) / h  # triangle hold: weight of the previous sample

    def reset(self) -> None:
        self._started = False
        self.W[:] = 0.0
        self.y[:] = 0.0

    def update(self, Yp: np.ndarray, Yg: np.ndarray, applied_effort: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(W, y) at this sample from Yp, Yg at this sample and the effort held since the last."""
        mu, b, c = self._mu, self._b, self._c
        if not self._started:
            self._Fp[:] = Yp
            self._Fg[:] = 0.0
            self.y[:] = 0.0
            self._started = True
        else:
            for F, prev, now in ((self._Fp, self._Yp_prev, Yp), (self._Fg, self._Yg_prev, Yg)):
                F *= mu
                np.multiply(prev, b, out=self._tmp)
                F += self._tmp
                np.multiply(now, c - b, out=self._tmp)
                F += self._tmp
            self.y *= mu
            self.y += c * applied_effort
        self._Yp_prev[:] = Yp
        self._Yg_prev[:] = Yg
        np.subtract(Yp, self._Fp, out=self.W)
        self.W *= self.lambda_f
        self.W += self._Fg
        return self.W, self.y
