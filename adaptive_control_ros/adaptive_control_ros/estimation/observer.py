"""Per-joint discrete-time Kalman observer of position and velocity from encoder positions
(report, section 5.2 and appendix F).

Model of joint i (report eq. F.1-F.4, one axis): a double integrator driven by the effort
through the input gain 1/a_i, with Coulomb friction f_i taken off the effort as the report's
input ``u - (a3/k1) sign(x')`` does,

    q_i'' = (u_i - f_i sign(q_i')) / a_i + w_i,      y_i = q_i + v_i,

sampled with the effort held over the period T (zero-order hold, the plant's)::

    A = [[1, T], [0, 1]],  B = [T^2/2, T] / a_i,  the acceleration noise w_i held likewise.

At sample k the observer takes y_k and the effort u_{k-1} applied over [t_{k-1}, t_k] (the
plant's ``applied_effort``, the effort field of its joint state) and

    x_{k|k-1} = the model integrated over the period from x_{k-1|k-1} with u_{k-1} held
                (A x + B u without friction; with it, stick-slip within the period)  one sample ahead
    x_{k|k}   = x_{k|k-1} + M (y_k - q_{k|k-1})                                      corrected

It returns x_{k|k}, the estimate at t_k, since in lockstep the command computed from it is
applied at t_k. The prediction x_{k|k-1} is the report's one-sample-ahead estimate, made from
y_{k-1} and the input: the report's predictor ``x^ = A x^ + B u + K (y - C x^)`` with K = A M.

The gain M comes from the discrete algebraic Riccati equation of the measurement and process
variances (``riccati_gain``) or from filter poles: the report's continuous poles
-37.27 +- 37.27 i mapped by z = exp(s T) (``pole_placement_gain``). The model's a_i, f_i are
the controller's nominal values or, by option (``EstimatedParameters``), an adaptive law's
current estimates: the report's "adaptive version of the observer".
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from msgs_schema.values import per_joint


def _check_period(period: float) -> None:
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period {period} must be a positive number of seconds")


def riccati_gain(
    period: float, measurement_variance: Sequence[float], process_variance: Sequence[float]
) -> np.ndarray:
    """Steady-state Kalman gain M (n x 2, rows [m_q, m_v]) of each joint's sampled double
    integrator: P from the filter DARE ``P = A P A' - A P C' (C P C' + r)^-1 C P A' + q G G'``
    (scipy ``solve_discrete_are`` on the dual system), ``M = P C' / (C P C' + r)``.

    ``measurement_variance`` r_i in position units squared (rad^2 or m^2),
    ``process_variance`` q_i of the acceleration held over a period ((rad/s^2)^2).
    """
    from scipy.linalg import solve_discrete_are  # here: the pole-placement observer does without
    _check_period(period)
    r = np.atleast_1d(np.asarray(measurement_variance, dtype=float))
    q = per_joint("process_variance", process_variance, r.size)
    if not np.all(r > 0) or not np.all(q > 0):
        raise ValueError(f"variances must be > 0: measurement {r.tolist()}, process {q.tolist()}")
    T = period
    A = np.array([[1.0, T], [0.0, 1.0]])
    G = np.array([T * T / 2.0, T])
    n = r.size
    P = solve_discrete_are(
        np.broadcast_to(A.T, (n, 2, 2)),
        np.broadcast_to(np.array([[1.0], [0.0]]), (n, 2, 1)),
        q[:, None, None] * np.outer(G, G),
        r[:, None, None],
    )
    return P[:, :, 0] / (P[:, 0, 0] + r)[:, None]


def pole_placement_gain(
    period: float, pole_real: Sequence[float], pole_imag: Sequence[float]
) -> np.ndarray:
    """Gain M (n x 2) that puts the poles of the estimation error ``(I - M C) A`` at
    ``z = exp(s T)``, s = pole_real +- i pole_imag (report appendix F: -37.27 +- 37.27 i).

    With L = A M the error poles are those of A - L C, characteristic polynomial
    ``z^2 - (2 - l1) z + 1 - l1 + T l2``; matching ``z^2 - (z1 + z2) z + z1 z2`` gives
    l1 = 2 - (z1 + z2), l2 = (1 + z1 z2 - (z1 + z2)) / T, and M = A^-1 L.
    """
    _check_period(period)
    re = np.atleast_1d(np.asarray(pole_real, dtype=float))
    im = per_joint("pole_imag", pole_imag, re.size)
    if not np.all(np.isfinite(re)) or not np.all(re < 0):
        raise ValueError(f"filter poles must be stable (real part < 0), got real parts {re.tolist()}")
    if not np.all((im >= 0) & (im * period < np.pi)):
        raise ValueError(
            f"imaginary parts {im.tolist()} must lie in [0, pi/T = {np.pi / period:.6g}) rad/s"
            " (beyond it exp(sT) aliases)"
        )
    T = period
    z_sum = 2.0 * np.exp(re * T) * np.cos(im * T)
    z_prod = np.exp(2.0 * re * T)
    l1 = 2.0 - z_sum
    l2 = (1.0 + z_prod - z_sum) / T
    return np.column_stack((l1 - T * l2, l2))


def error_poles(period: float, gain: np.ndarray) -> np.ndarray:
    """Eigenvalues (n x 2, complex) of each joint's estimation-error matrix (I - M C) A."""
    T = period
    A = np.array([[1.0, T], [0.0, 1.0]])
    gain = np.atleast_2d(gain)
    IMC = np.zeros((gain.shape[0], 2, 2))
    IMC[:, 0, 0] = 1.0 - gain[:, 0]
    IMC[:, 1, 0] = -gain[:, 1]
    IMC[:, 1, 1] = 1.0
    return np.linalg.eigvals(IMC @ A)


@dataclass
class EstimatedParameters:
    """An adaptive law's estimate a^ as the observer's model (report F, adaptive version):
    ``estimate()`` returns a^; a_i = a^[inertia_index[i]], f_i = a^[friction_index[i]].

    XY-table (a = [a1, a2, a3, a4]): inertia_index [0, 1], friction_index [2, 3]. Inertias
    below ``min_inertia`` are held there, friction below 0 at 0: the report warns that small
    estimates make B large and the estimate fluctuate.
    """

    estimate: Callable[[], np.ndarray]
    inertia_index: Sequence[int]
    friction_index: Optional[Sequence[int]]
    min_inertia: Sequence[float] | float


REPORT_POLE = (-37.27, 37.27)
"""Report appendix F: continuous filter poles -37.27 +- 37.27 i (per axis)."""
REPORT_MEASUREMENT_VARIANCE = 3.5e-11 / 0.01**2
"""Report appendix F: R_x = 3.5e-11 m^2 on x = rx phi1, rx = 0.01 m, in rad^2."""
REPORT_PROCESS_VARIANCE = REPORT_MEASUREMENT_VARIANCE * (REPORT_POLE[0] ** 2 + REPORT_POLE[1] ** 2) ** 2
"""q = r w0^4 (w0 = |pole|): the Kalman filter whose poles are the report's (docs/observer.md)."""
OBSERVER_PARAMETERS = ("model", "control_period", "gain_method", "filter_pole_real",
                       "filter_pole_imag", "measurement_variance", "process_variance",
                       "inertia", "friction", "use_measured_velocity", "use_sim_time")
"""observer_node's parameters."""


def observer_gain(period: float, values) -> np.ndarray:
    """The gain observer_node's parameters ask for (``gain_method``: poles or riccati)."""
    if values["gain_method"] == "poles":
        return pole_placement_gain(period, values["filter_pole_real"], values["filter_pole_imag"])
    return riccati_gain(period, values["measurement_variance"], values["process_variance"])


def model_defaults(model: str) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(actuated joints, inertia a_i, Coulomb friction f_i) of an MJCF model, the defaults of
    observer_node: the diagonal of M(q0) and the frictionloss of each actuated joint."""
    from plant_sim_ros.plant import MujocoPlant

    plant = MujocoPlant(model, stepped=False)
    return (list(plant.actuated_names), np.diag(plant.mass_matrix())[plant.actuated],
            plant.model.dof_frictionloss[plant.actuated])


def observer_defaults(model: str) -> dict:
    """Every observer_node parameter's default for ``model``."""
    joints, inertia, friction = model_defaults(model)
    n = len(joints)
    return {"model": model, "control_period": 1e-3, "gain_method": "poles",
            "filter_pole_real": [REPORT_POLE[0]] * n, "filter_pole_imag": [REPORT_POLE[1]] * n,
            "measurement_variance": [REPORT_MEASUREMENT_VARIANCE] * n,
            "process_variance": [REPORT_PROCESS_VARIANCE] * n, "inertia": inertia.tolist(),
            "friction": friction.tolist(), "use_measured_velocity": False}


class JointObserver:
    """Kalman observer of n decoupled joints, vectorised; see the module docstring.

    ``gain``: n x 2 from ``riccati_gain`` or ``pole_placement_gain``; ``inertia`` a_i > 0 and
    ``friction`` f_i >= 0 (Coulomb, default 0) per joint; ``estimated`` replaces them by an
    adaptive law's a^ at every sample.
    """

    @classmethod
    def from_parameters(cls, values: dict) -> "JointObserver":
        """The observer observer_node builds from its parameter ``values`` (a params file's
        ``ros__parameters``; missing: ``observer_defaults`` of its model). Unknown names raise
        ValueError."""
        unknown = sorted(set(values) - set(OBSERVER_PARAMETERS))
        if unknown:
            raise ValueError(f"observer_node has no parameter {', '.join(unknown)}")
        full = {**observer_defaults(values.get("model", "xy_table")), **values}
        period = float(full["control_period"])
        return cls(period, observer_gain(period, full), full["inertia"], full["friction"])

    def __init__(
        self,
        period: float,
        gain: np.ndarray,
        inertia: Sequence[float],
        friction: Optional[Sequence[float]] = None,
        estimated: Optional[EstimatedParameters] = None,
    ):
        _check_period(period)
        self.period = period
        self._inertia = np.atleast_1d(np.asarray(inertia, dtype=float)).copy()
        self.n = n = self._inertia.size
        self._friction = np.zeros(n)
        self._gain = np.zeros((n, 2))
        self._gain_q, self._gain_v = np.zeros(n), np.zeros(n)
        self.set_gain(gain)
        self.set_model(inertia, np.zeros(n) if friction is None else friction)
        self.estimated = estimated
        if estimated is not None:
            self._inertia_index = np.asarray(estimated.inertia_index, dtype=int)
            fi = estimated.friction_index
            self._friction_index = None if fi is None else np.asarray(fi, dtype=int)
            self._min_inertia = per_joint("min_inertia", estimated.min_inertia, n)
            if self._inertia_index.shape != (n,) or (
                self._friction_index is not None and self._friction_index.shape != (n,)
            ):
                raise ValueError(f"estimated parameters need one inertia (and friction) index per joint ({n})")
            if not np.all(self._min_inertia > 0):
                raise ValueError(f"min_inertia {self._min_inertia.tolist()} must be > 0")
        # state and per-step buffers
        self.position = np.zeros(n)
        self.velocity = np.zeros(n)
        self.predicted_position = np.zeros(n)
        self.predicted_velocity = np.zeros(n)
        self.innovation = np.zeros(n)
        self._acc1, self._acc2, self._t_stop = np.zeros(n), np.zeros(n), np.zeros(n)
        self._sign, self._tmp = np.zeros(n), np.zeros(n)
        self._mask = np.zeros(n, dtype=bool)
        self.initialised = False

    # -- configuration -------------------------------------------------------------------------
    @property
    def gain(self) -> np.ndarray:
        return self._gain

    def set_gain(self, gain: np.ndarray) -> None:
        """New gain (n x 2) from the next update on; the estimate is kept."""
        gain = np.asarray(gain, dtype=float)
        if gain.shape != (self.n, 2) or not np.all(np.isfinite(gain)):
            raise ValueError(f"gain must be {self.n} x 2 finite values, got shape {gain.shape}")
        poles = np.abs(error_poles(self.period, gain))
        if np.any(poles >= 1.0):
            raise ValueError(f"gain gives unstable error poles |z| = {poles.max():.6g} >= 1")
        self._gain[:] = gain
        self._gain_q[:], self._gain_v[:] = gain[:, 0], gain[:, 1]

    def set_model(self, inertia: Sequence[float], friction: Sequence[float]) -> None:
        """Nominal inertia a_i > 0 and Coulomb friction f_i >= 0 per joint."""
        a = per_joint("inertia", inertia, self.n)
        f = per_joint("friction", friction, self.n)
        if not np.all(a > 0) or not np.all(f >= 0):
            raise ValueError(f"inertia must be > 0 and friction >= 0, got {a.tolist()}, {f.tolist()}")
        self._inertia[:] = a
        self._friction[:] = f

    @property
    def inertia(self) -> np.ndarray:
        return self._inertia

    @property
    def friction(self) -> np.ndarray:
        return self._friction

    def _predict(self, u: np.ndarray) -> None:
        """x_{k|k-1}: the model integrated exactly over the period with u held. With
        Coulomb friction the velocity may reach 0 within the period at t_stop = -v / acc1
        (acc1 = (u - f sign v) / a); from there the joint sticks if |u| <= f, else it moves
        with acc2 = (u - f sign u) / a. Without friction t_stop = T: q + T v + T^2/2 u/a."""
        T, a, f = self.period, self._inertia, self._friction
        q, v = self.position, self.velocity
        qp, vp = self.predicted_position, self.predicted_velocity
        s, acc1, acc2, t_stop = self._sign, self._acc1, self._acc2, self._t_stop
        tmp, mask = self._tmp, self._mask
        # phase 1, moving: acc1 = (u - f sign v) / a until t_stop
        np.sign(v, out=s)
        np.multiply(f, s, out=acc1)
        np.subtract(u, acc1, out=acc1)
        acc1 /= a
        t_stop.fill(T)
        np.multiply(v, acc1, out=tmp)
        np.less(tmp, 0.0, out=mask)  # decelerating: stops at -v / acc1 if within T
        np.divide(v, acc1, out=tmp, where=mask)
        np.negative(tmp, out=tmp)
        np.minimum(tmp, T, out=t_stop, where=mask)
        np.equal(v, 0.0, out=mask)
        np.copyto(t_stop, 0.0, where=mask)  # at rest: phase 2 from the start
        # qp = q + t (v + v_end) / 2 with v_end = v + acc1 t
        np.multiply(acc1, t_stop, out=vp)
        vp += v
        np.add(v, vp, out=qp)
        qp *= 0.5
        qp *= t_stop
        qp += q
        # phase 2, from rest over T - t_stop: sticks if |u| <= f
        np.abs(u, out=tmp)
        np.greater(tmp, f, out=mask)
        np.sign(u, out=s)
        s *= mask
        np.multiply(f, s, out=acc2)
        np.subtract(u, acc2, out=acc2)
        acc2 *= mask
        acc2 /= a
        np.subtract(T, t_stop, out=tmp)  # r, 0 where phase 1 lasts the period
        acc2 *= tmp
        vp += acc2  # acc2 r
        acc2 *= tmp
        acc2 *= 0.5
        qp += acc2  # acc2 r^2 / 2

    # -- stepping --------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the estimate: the next update starts from its measurement at rest."""
        self.initialised = False

    def update(
        self,
        q_measured: np.ndarray,
        applied_effort: np.ndarray,
        dq_measured: Optional[np.ndarray] = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Estimate (q, q') at the sample of ``q_measured`` from it and the effort applied over
        the period that ended there; ``dq_measured``, if given, is trusted as the velocity.

        Returns views of the observer's state, valid until the next update. The first update
        after construction or ``reset`` takes the measurement with zero velocity.
        """
        q_hat, v_hat = self.position, self.velocity
        if not self.initialised:
            q_hat[:] = q_measured
            v_hat[:] = 0.0 if dq_measured is None else dq_measured
            self.predicted_position[:] = q_hat
            self.predicted_velocity[:] = v_hat
            self.innovation[:] = 0.0
            self.initialised = True
            return q_hat, v_hat
        if self.estimated is not None:
            a_hat = self.estimated.estimate()
            np.take(a_hat, self._inertia_index, out=self._inertia)
            np.maximum(self._inertia, self._min_inertia, out=self._inertia)
            if self._friction_index is not None:
                np.take(a_hat, self._friction_index, out=self._friction)
                np.maximum(self._friction, 0.0, out=self._friction)
        self._predict(applied_effort)
        # correction with the innovation y - q_{k|k-1}
        np.subtract(q_measured, self.predicted_position, out=self.innovation)
        np.multiply(self._gain_q, self.innovation, out=q_hat)
        q_hat += self.predicted_position
        np.multiply(self._gain_v, self.innovation, out=v_hat)
        v_hat += self.predicted_velocity
        if dq_measured is not None:
            v_hat[:] = dq_measured
        return q_hat, v_hat
