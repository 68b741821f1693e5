"""Computed-torque and adaptive computed-torque laws of the report (seed 002), on the regressor
of the MJCF robot (``regressor.Regressor``).

All four use the Slotine-Li law (report eq. 2.3-2.5, 2.8)

    tau = Y(q, q', q_r', q_r'') a^ - KD s,   s = q~' + Lambda q~,   q_r' = q_d' - Lambda q~,

with ``q~ = q - q_d`` and ``tau`` the effort along each MJCF joint axis. They differ in a^:
- ``computed_torque``: a^ fixed (the non-adaptive baseline of report appendix H.3);
- ``direct``: a^' = -Gamma Y^T s (report eq. 2.4, A.10);
- ``indirect``: a^' = -k1 P W^T e (report eq. 3.12);
- ``composite``: a^' = -k1 P (Y^T s + W^T R e) (report eq. 2.25, 3.11);
with the prediction error ``e = W a^ - y`` of the filtered model (report eq. 2.12-2.14, 5.5; y the
filtered applied effort) and P from ``estimators.GainMatrix``.

Discretisation at the control period T: the effort is held over the period; a^ and P are
advanced once per sample after the effort is computed (direct: forward Euler; indirect and
composite: the prediction update of ``estimators.PredictionUpdate``, the composite drift ``k1 T P Y^T s`` subtracted
from a^ first).

Array gains take one value per joint (per parameter), or one value for all; Gamma, P0 and R
also take a full symmetric matrix (row-major). Setting a0 (P0) at run time restarts the estimate
(the gain matrix) from it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msgs_schema.values import per_joint

from ..estimation.estimators import ESTIMATORS, GainMatrix
from . import kernels
from .base import ControlLaw, gain_field
from .sampled_data import check_feedback_gain
from ..model.regressor import FRICTION_CHOICES, PARAMETERISATIONS, FilteredRegressor, Regressor, parameter_names
from ..model.robot_model import RobotModel

BIG = 1e9


# --------------------------------------------------------------------------------------------
# Gains
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ComputedTorqueGains:
    """Gains shared by every Slotine-Li law; for ``computed_torque`` a0 is the fixed estimate."""

    kd: tuple = gain_field((100.0,), "KD: feedback gain on s, per joint or one for all (report eq. 2.3) "
                   "[N s/m or N m s/rad]", low=0.0, high=BIG, length="joints")
    lam: tuple = gain_field((10.0,), "Lambda: s = q~' + Lambda q~, per joint or one for all (report eq. "
                    "2.5) [1/s]", low=0.0, high=1e5, length="joints")
    a0: tuple = gain_field((0.0,), "a^(0): initial parameter estimate (computed_torque: the fixed "
                   "parameters), per parameter or one for all; setting it restarts the estimate",
                   low=-BIG, high=BIG, length="parameters")
    a0_model_scale: float = gain_field(0.0, "a^(0) = a0 + this scale x the controller model's own "
                               "parameters (its MJCF or URDF inertials): 1 = computed torque with "
                               "the file's values, 0.7 = a start 30 % low, 0 = a0 alone; setting it "
                               "restarts the estimate", low=-1e3, high=1e3)
    parameterisation: str = gain_field("base", "parameters a: 'base' (identifiable combinations of the "
                               "MJCF's, any robot) or 'seed' (report: TR-robot a1..a3, XY-table "
                               "a1..a4)", choices=PARAMETERISATIONS, read_only=True)
    friction: str = gain_field("model", "friction columns: 'model' where the MJCF declares damping or "
                       "frictionloss, else on every joint or none", choices=FRICTION_CHOICES,
                       read_only=True)
    coulomb_band: float = gain_field(0.0, "sign(q') replaced by a linear ramp for |q'| below this band; "
                             "0: exact sign [rad/s or m/s]", low=0.0, high=1e3)

    def validate(self) -> None:
        if self.parameterisation not in PARAMETERISATIONS:
            raise ValueError(f"parameterisation: {self.parameterisation!r} is not one of {PARAMETERISATIONS}")
        if self.friction not in FRICTION_CHOICES:
            raise ValueError(f"friction: {self.friction!r} is not one of {FRICTION_CHOICES}")


@dataclass(frozen=True)
class _BoundedGains(ComputedTorqueGains):
    lower: tuple = gain_field((-BIG,), f"lower bounds of a^, per parameter or one for all; a^ is "
                      f"projected onto them after each update (-{BIG:g}: none)",
                      low=-BIG, high=BIG, length="parameters")
    upper: tuple = gain_field((BIG,), f"upper bounds of a^, per parameter or one for all ({BIG:g}: none)",
                      low=-BIG, high=BIG, length="parameters")


@dataclass(frozen=True)
class DirectGains(_BoundedGains):
    gamma: tuple = gain_field((1000.0,), "Gamma: adaptation gain of a^' = -Gamma Y^T s (report eq. 2.4): "
                      "diagonal, one value for all, or a full symmetric matrix",
                      low=-BIG, high=BIG, length="parameters")


@dataclass(frozen=True)
class IndirectGains(_BoundedGains):
    estimator: str = gain_field("bgf", "gain update of P (report section 2.3): gradient, sls, efls, bgf",
                        choices=ESTIMATORS)
    p0: tuple = gain_field((1.0,), "P(0): diagonal, one value for all, or a full symmetric matrix; setting "
                   "it restarts P", low=-BIG, high=BIG, length="parameters")
    lambda_f: float = gain_field(10.0, "bandwidth of the filter lambda_f / (p + lambda_f) of the prediction "
                         "model (report eq. 2.10) [1/s]", low=1e-6, high=1e6)
    lambda0: float = gain_field(100.0, "forgetting rate: EFLS's constant lambda, BGF's maximum lambda0 "
                        "(report eq. 2.19, 2.21) [1/s]", low=0.0, high=1e6)
    k0: float = gain_field(10.0, "BGF bound of ||P|| (report eq. 2.21)", low=1e-12, high=BIG)
    k1: float = gain_field(10.0, "scale of the adaptation law (report eq. 3.11, 3.12)", low=0.0, high=BIG)


@dataclass(frozen=True)
class CompositeGains(IndirectGains):
    r: tuple = gain_field((1.0,), "R: weight of the prediction error (report eq. 2.25): per joint, one "
                  "for all, or a full symmetric matrix", low=-BIG, high=BIG, length="joints")


# --------------------------------------------------------------------------------------------
# Checks
# --------------------------------------------------------------------------------------------
def _matrix(name: str, values, size: int) -> np.ndarray:
    """Symmetric positive-definite matrix from one value, a diagonal or a full row-major matrix."""
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size == 1:
        M = v[0] * np.eye(size)
    elif v.size == size:
        M = np.diag(v)
    elif v.size == size * size:
        M = v.reshape(size, size)
        if not np.allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, np.abs(M).max())):
            raise ValueError(f"{name}: the matrix is not symmetric")
    else:
        raise ValueError(f"{name}: {v.size} values given, {size}, {size * size} or one expected")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name}: not finite")
    if np.linalg.eigvalsh(M)[0] <= 0:
        raise ValueError(f"{name}: not positive definite (smallest eigenvalue {np.linalg.eigvalsh(M)[0]:.3g})")
    return M


def _changed(new, old) -> bool:
    return not np.array_equal(np.asarray(new, dtype=float), np.asarray(old, dtype=float))


def _n_parameters(gains, model: RobotModel) -> int:
    return len(parameter_names(model, gains.friction, gains.parameterisation))


def _initial_estimate(gains, model: RobotModel) -> np.ndarray:
    """a^(0) = a0 + a0_model_scale a_model (``Regressor.model_parameters``: the file's values)."""
    a0 = per_joint("a0", gains.a0, _n_parameters(gains, model))
    if gains.a0_model_scale == 0.0:
        return a0
    regressor = Regressor(model, gains.friction, gains.parameterisation)
    return a0 + gains.a0_model_scale * regressor.model_parameters()


# --------------------------------------------------------------------------------------------
# Laws
# --------------------------------------------------------------------------------------------
class ComputedTorqueLaw(ControlLaw):
    """tau = Y a - KD s with fixed a (report appendix H.3: the Slotine-Li law without adaptation)."""

    name = "computed_torque"

    def __init__(self, model: RobotModel, gains, dt: float):
        self.validate_gains(gains, model, dt)
        super().__init__(model.n, dt)
        self.model = model
        self.regressor = Regressor(model, gains.friction, gains.parameterisation, gains.coulomb_band)
        self.parameter_names = self.regressor.names
        p = self.regressor.p
        self.parameter_estimate = np.zeros(p)
        self._a = np.zeros(p)
        self._dq_r, self._ddq_r = np.zeros(model.n), np.zeros(model.n)
        self.set_gains(gains)
        self.reset()

    # -- gains -------------------------------------------------------------------------------
    @classmethod
    def validate_gains(cls, gains, model: RobotModel, dt: float) -> str | None:
        """Refused: KD or Lambda not positive, wrong lengths, KD beyond the sampled-data
        limit (``sampled_data.check_feedback_gain``). The Slotine-Li laws never clamp: None."""
        gains.validate()
        n, p = model.n, _n_parameters(gains, model)
        kd = per_joint("kd", gains.kd, n)
        lam = per_joint("lam", gains.lam, n)
        if np.any(kd <= 0):
            raise ValueError("kd: KD must be positive definite (every value > 0)")
        if np.any(lam <= 0):
            raise ValueError("lam: Lambda must be positive definite (every value > 0)")
        _initial_estimate(gains, model)
        check_feedback_gain("kd", kd, model, dt)
        return None

    def _apply_gains(self, gains, old) -> None:
        n, p = self.n, self.regressor.p
        self._minus_kd = -per_joint("kd", gains.kd, n)
        self._lam = per_joint("lam", gains.lam, n)
        self.regressor.coulomb_band = gains.coulomb_band
        if old is None or _changed(gains.a0, old.a0) or gains.a0_model_scale != old.a0_model_scale:
            self._a0 = _initial_estimate(gains, self.model)
            self._a[:] = self._a0

    def set_gains(self, gains) -> None:
        old = self.gains
        if old is not None and (gains.parameterisation, gains.friction) != (old.parameterisation, old.friction):
            raise ValueError("parameterisation and friction fix the regressor: build a new law to change them")
        self._apply_gains(gains, old)
        self._gains = gains

    def reset(self) -> None:
        self._a[:] = self._a0
        self.parameter_estimate[:] = self._a0

    # -- control -----------------------------------------------------------------------------
    def _errors(self, q, dq, q_d, dq_d, ddq_d, s) -> None:
        """s = q~' + Lambda q~, q_r' = q_d' - Lambda q~, q_r'' = q_d'' - Lambda q~' (q~ = q - q_d)."""
        kernels.slotine_li_errors(q, dq, q_d, dq_d, ddq_d, self._lam, s, self._dq_r, self._ddq_r)

    def compute(self, q, dq, q_d, dq_d, ddq_d, applied_effort):
        """tau = Y a^ - KD s (``kernels.slotine_li_effort``)."""
        self._errors(q, dq, q_d, dq_d, ddq_d, self.sliding_variable)
        kernels.slotine_li_effort(self.regressor.slotine_li(q, dq, self._dq_r, self._ddq_r),
                                  self._a, self._minus_kd, self.sliding_variable,
                                  self.parameter_estimate, self.effort)
        return self.effort


class _BoundedLaw(ComputedTorqueLaw):
    """A law that adapts a^ within the box [lower, upper]."""

    @classmethod
    def validate_gains(cls, gains, model, dt) -> str | None:
        super().validate_gains(gains, model, dt)
        p = _n_parameters(gains, model)
        a0 = _initial_estimate(gains, model)
        lower, upper = per_joint("lower", gains.lower, p), per_joint("upper", gains.upper, p)
        if np.any(lower > upper):
            raise ValueError("lower, upper: a lower bound exceeds its upper bound")
        if np.any(a0 < lower) or np.any(a0 > upper):
            raise ValueError("a0: the initial estimate lies outside [lower, upper]")
        return None

    def _apply_gains(self, gains, old) -> None:
        super()._apply_gains(gains, old)
        p = self.regressor.p
        self._lower, self._upper = per_joint("lower", gains.lower, p), per_joint("upper", gains.upper, p)
        self._bounded = bool(np.any(self._lower > -BIG) or np.any(self._upper < BIG))


class DirectLaw(_BoundedLaw):
    """Slotine-Li direct adaptation a^' = -Gamma Y^T s (report eq. 2.4), forward Euler."""

    name = "direct"

    @classmethod
    def validate_gains(cls, gains, model, dt) -> str | None:
        super().validate_gains(gains, model, dt)
        _matrix("gamma", gains.gamma, _n_parameters(gains, model))
        return None

    def __init__(self, model, gains, dt):
        super().__init__(model, gains, dt)
        self._Ys = np.zeros(self.regressor.p)  # the step's Y^T s

    def _apply_gains(self, gains, old) -> None:
        super()._apply_gains(gains, old)
        self._gamma_dt = _matrix("gamma", gains.gamma, self.regressor.p) * self.dt

    def compute(self, q, dq, q_d, dq_d, ddq_d, applied_effort):
        """tau = Y a^ - KD s, then a^ <- a^ - Gamma T Y^T s projected (``kernels.direct_step``)."""
        self._errors(q, dq, q_d, dq_d, ddq_d, self.sliding_variable)
        kernels.direct_step(self.regressor.slotine_li(q, dq, self._dq_r, self._ddq_r),
                            self.sliding_variable, self._minus_kd, self._gamma_dt, self._a,
                            self.parameter_estimate, self.effort, self._lower, self._upper,
                            self._bounded, self._Ys)
        return self.effort


class IndirectLaw(_BoundedLaw):
    """Prediction-error adaptation a^' = -k1 P W^T e (report eq. 3.12) with P from the chosen
    estimator; the control law is still Slotine-Li's."""

    name = "indirect"
    has_estimator = True
    uses_tracking_error = False

    def __init__(self, model, gains, dt):
        self.filter = None
        self.gain_matrix = None
        super().__init__(model, gains, dt)
        self.prediction_error = np.zeros(self.n)
        self._velocities = self.regressor.velocities  # q' +- e_i/4, written by the errors kernel
        self._work = np.zeros(kernels.prediction_error_work_size(self.n, self.regressor.p))

    @classmethod
    def validate_gains(cls, gains, model, dt) -> str | None:
        super().validate_gains(gains, model, dt)
        p = _n_parameters(gains, model)
        P0 = _matrix("p0", gains.p0, p)
        if gains.estimator not in ESTIMATORS:
            raise ValueError(f"estimator: {gains.estimator!r} is not one of {', '.join(ESTIMATORS)}")
        if gains.lambda_f * dt > 1.0:
            raise ValueError(f"lambda_f: {gains.lambda_f} 1/s is beyond the sampling rate 1/T = {1 / dt:g} 1/s")
        if gains.estimator in ("efls", "bgf") and gains.lambda0 * dt > 1.0:
            raise ValueError(f"lambda0: lambda0 T = {gains.lambda0 * dt:.3g} > 1 (BGF keeps ||P|| <= k0 "
                             "only for lambda0 T <= 1)")
        if gains.estimator == "bgf" and np.linalg.eigvalsh(P0)[-1] > gains.k0:
            raise ValueError(f"k0: ||P0|| = {np.linalg.eigvalsh(P0)[-1]:.6g} exceeds the BGF bound k0 = {gains.k0:g}")
        return None

    @staticmethod
    def _weight(gains, n: int) -> np.ndarray:
        """R of the prediction term: I for the indirect law (eq. 3.12)."""
        return np.eye(n)

    def _apply_gains(self, gains, old) -> None:
        super()._apply_gains(gains, old)
        n, p = self.n, self.regressor.p
        self._h = gains.k1 * self.dt
        self._hR = self._h * self._weight(gains, n)
        self._s = np.zeros(n)  # s of a step, the law's own once the step succeeded
        if self.filter is None:
            self.filter = FilteredRegressor(n, p, gains.lambda_f, self.dt)
        elif gains.lambda_f != old.lambda_f:
            self.filter.set_bandwidth(gains.lambda_f)
        P0 = _matrix("p0", gains.p0, p)
        if self.gain_matrix is None:
            self.gain_matrix = GainMatrix(gains.estimator, P0, self.dt, gains.lambda0, gains.k0)
        else:
            self.gain_matrix.kind = gains.estimator
            self.gain_matrix.forgetting, self.gain_matrix.k0 = gains.lambda0, gains.k0
            if _changed(gains.p0, old.p0):
                self.gain_matrix.P0 = P0
                self.gain_matrix.reset()
        self.gain_matrix_norm = self.gain_matrix.norm

    def reset(self) -> None:
        super().reset()
        self.gain_matrix.reset()
        self.filter.reset()
        self.gain_matrix_norm = self.gain_matrix.norm

    def compute(self, q, dq, q_d, dq_d, ddq_d, applied_effort):
        """One step: the errors, the regressors (Y, Yp, Yg) and ``advance``."""
        kernels.slotine_li_errors_shifted(q, dq, q_d, dq_d, ddq_d, self._lam, self._s, self._dq_r,
                                          self._ddq_r, self._velocities)
        return self.advance(self.regressor.all(q, dq, self._dq_r, self._ddq_r, shifted=True),
                            applied_effort)

    def advance(self, regressors, applied_effort):
        """The step after the regressors (``kernels.prediction_error_step``, on the law's work
        array); transactional: the kernel writes the new state only once every solve
        succeeded, so a failed one (the prediction update's I + W U singular, the gain
        matrix's mu/c I + W P W^T not positive definite) leaves the law as it was before the
        call and raises LinAlgError."""
        gm, f = self.gain_matrix, self.filter
        status, norm, rate = kernels.prediction_error_step(
            regressors, applied_effort, self._s, self._minus_kd, self._a, self.sliding_variable,
            self.parameter_estimate, self.effort, f.lambda_f, f.mu, f.b, f.c, f.started, f.Z,
            f.X_prev, f.y, f.W, self.prediction_error, gm.P, gm.code, gm.dt, gm.forgetting,
            gm.k0, gm.norm, gm.norm_state, gm.norm_tolerance, self._hR, self._h,
            self.uses_tracking_error, self._lower, self._upper, self._bounded, self._work)
        if status == kernels.PREDICTION_UPDATE_FAILED:
            raise np.linalg.LinAlgError("I + W U singular: a^ not updated")
        if status == kernels.GAIN_MATRIX_FAILED:
            raise np.linalg.LinAlgError("mu/c I + W P W^T not positive definite: P not updated")
        f.started = True
        self.gain_matrix_norm = gm.norm  # ||P|| over the period (from its start)
        gm.norm, gm.rate = norm, rate
        return self.effort


class CompositeLaw(IndirectLaw):
    """Composite adaptation a^' = -k1 P (Y^T s + W^T R e) (report eq. 2.25, 3.11)."""

    name = "composite"
    uses_tracking_error = True

    @classmethod
    def validate_gains(cls, gains, model, dt) -> str | None:
        super().validate_gains(gains, model, dt)
        _matrix("r", gains.r, model.n)
        return None

    @staticmethod
    def _weight(gains, n: int) -> np.ndarray:
        """R of the prediction term (eq. 2.25)."""
        return _matrix("r", gains.r, n)


ADAPTIVE_LAWS = {
    "computed_torque": (ComputedTorqueLaw, ComputedTorqueGains),
    "direct": (DirectLaw, DirectGains),
    "indirect": (IndirectLaw, IndirectGains),
    "composite": (CompositeLaw, CompositeGains),
}
"""Law name -> (law class, gains dataclass); each law is built as ``Law(model, gains, dt)``."""

