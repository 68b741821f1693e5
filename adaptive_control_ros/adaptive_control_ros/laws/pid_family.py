"""Model-free laws of the PID family: the inverse-optimal PID and its auto-tuning (Choi, Oh, Oh,
Chung, ACC 2003), robust tracking with disturbance attenuation and self-tuning set-point
regulation (Nicosia & Tomei 1993, Theorems 1 and 2).

Sign convention: every seed's control input is already the effort sent, positive along the
joint axis of the MJCF (``M q'' + C q' + g = tau``): Choi's ``tau`` (his ``u = -tau`` is only a
change of name in his eq. (3)) and Nicosia-Tomei's ``u`` (their eq. (1)) enter the plant as
they are. Choi's error is ``e = q_d - q``, Nicosia-Tomei's is ``q - q_d``; each law keeps its
seed's sign and the telemetry ``sliding_variable`` is the seed's own s, e2 or q' + K(q - q_d).

Sampled-data limit: ``sampled_data.SampledDataLimit`` (the velocity gain d of each law, per joint,
against ``LIMIT_FRACTION`` of ``2 lambda_min(M) / T`` over the joint ranges).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msgs_schema.values import per_joint

from . import kernels
from .base import ControlLaw, gain_field
from .sampled_data import LIMIT_ACTIONS, LIMIT_FRACTION, SampledDataLimit, smallest_inertia  # noqa: F401


def _positive(gains, names) -> None:
    for name in names:
        values = np.atleast_1d(np.asarray(getattr(gains, name), dtype=float))
        if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0):
            raise ValueError(f"{name} must be positive and finite, got {getattr(gains, name)}")


def _nonnegative(gains, names) -> None:
    for name in names:
        values = np.atleast_1d(np.asarray(getattr(gains, name), dtype=float))
        if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values < 0):
            raise ValueError(f"{name} must be non-negative and finite, got {getattr(gains, name)}")


def _action(gains) -> None:
    if gains.limit_action not in LIMIT_ACTIONS:
        raise ValueError(
            f"limit_action: {gains.limit_action!r} is not one of {', '.join(LIMIT_ACTIONS)}"
        )


# -- inverse-optimal PID and its auto-tuning (Choi et al. 2003) ---------------------------------
@dataclass(frozen=True)
class PidGains:
    """Choi 2003 eq. (4): tau = (K + gamma^-2 I) s, s = e' + Kp e + KI int(e), e = q_d - q."""

    K: tuple = gain_field((0.1,), "K of tau = (K + gamma^-2) s (Choi eq. 4); the initial K^(0) when "
                    "auto-tuned (seed 0.1)", low=0.0, high=1e6, length="joints")
    Kp: tuple = gain_field((20.0,), "Kp of s = e' + Kp e + KI int(e) (1/s, seed 20)", low=0.0,
                     high=1e6, length="joints")
    KI: tuple = gain_field((100.0,), "KI of s (1/s^2, seed 100); Kp^2 > 2 KI (Choi C2)", low=0.0,
                     high=1e8, length="joints")
    gamma: float = gain_field(0.5, "L2 gain gamma > 0 of tau = (K + gamma^-2) s (seed 0.5)",
                         low=1e-3, high=1e3)
    integral_limit: tuple = gain_field((1.0,), "anti-windup: |int(e_i) dt| <= this (rad s)", low=0.0,
                                 high=1e6, length="joints")
    limit_action: str = gain_field("refuse", "gains beyond the sampled-data limit: refuse, or clamp "
                              "the gain K to it with a warning", choices=LIMIT_ACTIONS)

    def validate(self) -> None:
        _positive(self, ("K", "Kp", "KI", "gamma", "integral_limit"))
        _action(self)
        try:
            kp, ki = np.broadcast_arrays(np.asarray(self.Kp, float), np.asarray(self.KI, float))
        except ValueError:
            raise ValueError(f"Kp ({len(self.Kp)} values) and KI ({len(self.KI)}) differ in length")
        if np.any(kp ** 2 <= 2 * ki):
            raise ValueError(f"Kp^2 > 2 KI (Choi C2) fails: Kp = {self.Kp}, KI = {self.KI}")


@dataclass(frozen=True)
class AutotuningPidGains(PidGains):
    """Choi 2003 eq. (12)-(13), (16)-(17): K^_i' = Gamma_i s_i^2 while |s_i| > Kp_i |e_i|_t."""

    tuning_rate: tuple = gain_field((3000.0,), "Gamma_i of K^_i' = Gamma_i s_i^2 (Choi eq. 13; not "
                               "legible in the seed; 0: no tuning)", low=0.0, high=1e6,
                               length="joints")
    target_error: tuple = gain_field((0.02,), "target |e_i|_t (rad): no tuning while |s_i| <= "
                               "Kp_i |e_i|_t (Choi eq. 16-17, seed 0.02)", low=0.0, high=10.0,
                               length="joints")
    K_max: tuple = gain_field((1000.0,), "upper bound on K^_i (safety)", low=0.0, high=1e6,
                        length="joints")

    def validate(self) -> None:
        super().validate()
        _nonnegative(self, ("tuning_rate",))
        _positive(self, ("target_error", "K_max"))


class LimitedGainsLaw(ControlLaw):
    """A law whose gains the sampled-data limit bounds through its ``_limited(gains, n, limit)
    -> (bound, warning)`` (the PID laws' K, the self-tuning regulator's l1^)."""

    @classmethod
    def validate_gains(cls, gains, model, dt: float) -> str | None:
        """Raise ValueError with the reason; return a warning when limit_action clamps."""
        return cls._limited(gains, model.n, SampledDataLimit.of(model, dt))[1]


class PidLaw(LimitedGainsLaw):
    """Inverse-optimal PID, Choi 2003 eq. (4) with s of eq. (3); effort = tau.

    Anti-windup, from the law's own effort limits (``effort_limit``, the actuators' ctrlrange
    by default in the node), never from an effort echo: the integral of e_i is clamped to
    +-integral_limit_i, and it is frozen while joint i's last command exceeded its limit (the
    actuator clipped it) in the direction e_i would push it further. The command itself is sent
    as computed (the actuator clips it). ``gain`` is the K in use.
    """

    name = "pid"
    tunes_gains = True

    def __init__(self, model, gains: PidGains, dt: float):
        super().__init__(model.n, dt)
        self.limit = SampledDataLimit.of(model, dt)
        n = self.n
        self.gain = np.zeros(n)
        self.integral = np.zeros(n)
        self.set_gains(gains)
        self.reset()

    @classmethod
    def _largest_gain(cls, gains, n: int) -> tuple[np.ndarray, str]:
        """The largest K the loop may reach, per joint, and its name."""
        return per_joint("K", gains.K, n), "K"

    @classmethod
    def _limited(cls, gains, n: int, limit: SampledDataLimit):
        """(bound on K per joint, warning or None); ValueError when refused."""
        gains.validate()
        for name in ("Kp", "KI", "integral_limit"):
            per_joint(name, getattr(gains, name), n)
        top, label = cls._largest_gain(gains, n)
        limit.check_rate("Kp", per_joint("Kp", gains.Kp, n))
        inv_g2 = gains.gamma ** -2
        if inv_g2 >= limit.damping_max:
            raise ValueError(f"gamma^-2 = {inv_g2:.4g} alone exceeds the sampled-data limit "
                             f"{limit.damping_max:.4g} N m s/rad ({limit.explain()})")
        bound = np.minimum(top, limit.damping_max - inv_g2)
        warning = limit.check_damping(f"{label} + gamma^-2", float(top.max() + inv_g2),
                                      gains.limit_action, f"{label} <= {bound.min():.4g}")
        return bound, warning

    def set_gains(self, gains) -> None:
        n = self.n
        self._K_bound, self.warning = self._limited(gains, n, self.limit)
        self._gains = gains
        self._inv_g2 = gains.gamma ** -2
        self._Kp = per_joint("Kp", gains.Kp, n)
        self._KI = per_joint("KI", gains.KI, n)
        self._I_max = per_joint("integral_limit", gains.integral_limit, n)
        self._I_min = -self._I_max
        self.reset_gains()

    def reset_gains(self) -> None:
        """K^ back to K (within the limit); the node's reset service."""
        np.minimum(per_joint("K", self.gains.K, self.n), self._K_bound, out=self.gain)

    def reset(self) -> None:
        self.integral[:] = 0.0
        self.effort[:] = 0.0
        self.sliding_variable[:] = 0.0
        self.reset_gains()

    _tuning_dt = _s_target = np.zeros(0)  # fixed gains: no tuning (AutotuningPidLaw sets them)

    def compute(self, q, dq, q_d, dq_d, ddq_d, applied_effort=None):
        """Choi eq. (3)-(4) with the anti-windup above (``kernels.pid_step``)."""
        kernels.pid_step(q, dq, q_d, dq_d, self.effort_limit, self.dt, self._Kp, self._KI,
                         self._I_min, self._I_max, self._inv_g2, self.gain, self._K_bound,
                         self._tuning_dt, self._s_target, self.integral, self.sliding_variable,
                         self.effort)
        return self.effort


class AutotuningPidLaw(PidLaw):
    """Auto-tuning inverse-optimal PID, Choi 2003 eq. (12)-(13) with the decentralised
    criterion (16) and the target |s_i|_t = Kp_i |e_i|_t of eq. (17): K^_i' = Gamma_i s_i^2
    while |s_i| > |s_i|_t, 0 inside the non-tuning region; K^_i <= K_max_i (and the limit).
    ``gain`` is K^(t), kept across gain changes."""

    name = "autotuning_pid"

    @classmethod
    def _largest_gain(cls, gains, n):
        k_max = per_joint("K_max", gains.K_max, n)
        per_joint("tuning_rate", gains.tuning_rate, n)
        per_joint("target_error", gains.target_error, n)
        if np.any(per_joint("K", gains.K, n) > k_max):
            raise ValueError(f"K (the initial K^) = {gains.K} exceeds K_max = {gains.K_max}")
        return k_max, "K_max"

    def set_gains(self, gains) -> None:
        tuned = self.gain.copy()
        super().set_gains(gains)
        np.minimum(tuned, self._K_bound, out=self.gain)
        self._tuning_dt = per_joint("tuning_rate", gains.tuning_rate, self.n) * self.dt
        self._s_target = self._Kp * per_joint("target_error", gains.target_error, self.n)


# -- Nicosia & Tomei 1993 -------------------------------------------------------------------
@dataclass(frozen=True)
class RobustGains:
    """Nicosia-Tomei Theorem 1, eq. (29): u = -[k0 + k1 (q'^T q' + q_d'^T q_d')] e2."""

    k0: float = gain_field(10.0, "k0 of u = -[k0 + k1 (|q'|^2 + |q_d'|^2)] e2 (N m s/rad, seed 10)",
                      low=0.0, high=1e7)
    k1: float = gain_field(0.0, "k1 (N m s^3/rad^3; seed runs 0, 100, 1000)", low=0.0, high=1e7)
    k: float = gain_field(1000.0, "k of e2 = (q' - q_d') + k (q - q_d) (1/s; seed 'lo00' read as "
                     "1000)", low=0.0, high=1e6)
    speed_bound: float = gain_field(3.0, "largest |q'| and |q_d'| (rad/s) the sampled-data check "
                               "assumes", low=0.0, high=1e3)
    limit_action: str = gain_field("refuse", "gains beyond the sampled-data limit: refuse, or clamp "
                              "the velocity gain to it at run time with a warning",
                              choices=LIMIT_ACTIONS)

    def validate(self) -> None:
        _positive(self, ("k0", "k"))
        _nonnegative(self, ("k1", "speed_bound"))
        _action(self)


class RobustLaw(ControlLaw):
    """Robust tracking with disturbance attenuation, Nicosia-Tomei 1993 Theorem 1 / eq. (29);
    effort = u. ``gain`` is the velocity gain d = k0 + k1 (|q'|^2 + |q_d'|^2), bounded by the
    sampled-data limit; ``sliding_variable`` is e2."""

    name = "robust"

    def __init__(self, model, gains: RobustGains, dt: float):
        super().__init__(model.n, dt)
        self.limit = SampledDataLimit.of(model, dt)
        self.gain = np.zeros(1)
        self.set_gains(gains)

    @classmethod
    def _check(cls, gains, limit):
        """Warning or None; ValueError when refused."""
        gains.validate()
        limit.check_rate("k", np.array([gains.k]))
        if gains.k0 >= limit.damping_max:
            raise ValueError(f"k0 = {gains.k0:g} alone exceeds the sampled-data limit "
                             f"{limit.damping_max:.4g} N m s/rad ({limit.explain()})")
        worst = gains.k0 + 2.0 * gains.k1 * gains.speed_bound ** 2
        return limit.check_damping(
            f"k0 + 2 k1 speed_bound^2 (speed_bound = {gains.speed_bound:g} rad/s)", worst,
            gains.limit_action, f"k0 + k1 (|q'|^2 + |q_d'|^2) <= {limit.damping_max:.4g}")

    @classmethod
    def validate_gains(cls, gains, model, dt: float) -> str | None:
        """Raise ValueError with the reason; return a warning when limit_action clamps."""
        return cls._check(gains, SampledDataLimit.of(model, dt))

    def set_gains(self, gains) -> None:
        self.warning = self._check(gains, self.limit)
        self._gains = gains

    def reset(self) -> None:
        self.effort[:] = 0.0
        self.sliding_variable[:] = 0.0

    def compute(self, q, dq, q_d, dq_d, ddq_d, applied_effort=None):
        """Eq. (29) (``kernels.robust_step``)."""
        g = self.gains
        self.gain[0] = kernels.robust_step(q, dq, q_d, dq_d, g.k, g.k0, g.k1,
                                           self.limit.damping_max, self.sliding_variable,
                                           self.effort)
        return self.effort


@dataclass(frozen=True)
class SelfTuningGains:
    """Nicosia-Tomei Theorem 2: u = -l1^ [q' + K(q - q_d)](1 + q'^T q') + theta^."""

    K: tuple = gain_field((5.0,), "K of q' + K (q - q_d) (1/s, diagonal; seed k = 5)", low=0.0,
                    high=1e6, length="joints")
    l1_initial: float = gain_field(200.0, "l1^(0) (N m s/rad, seed 200)", low=0.0, high=1e7)
    l1_max: float = gain_field(220.0, "upper bound on l1^ (safety; with speed_bound, what the "
                          "sampled-data check takes)", low=0.0, high=1e7)
    theta_initial: tuple = gain_field((0.0,), "theta^(0) (N m; seed [0, -250, -50])", low=-1e6,
                                high=1e6, length="joints")
    estimate_rate: tuple = gain_field((1.0,), "rate Gamma_i of theta^_i' = -Gamma_i [q' + K(q - q_d)]_i"
                                " (Theorem 2: 1; 0 holds theta^_i, as the seed does for joint 1)",
                                low=0.0, high=1e6, length="joints")
    speed_bound: float = gain_field(2.0, "largest |q'| (rad/s) the sampled-data check assumes",
                               low=0.0, high=1e3)
    limit_action: str = gain_field("refuse", "gains beyond the sampled-data limit: refuse, or clamp "
                              "l1^ and the velocity gain to it with a warning",
                              choices=LIMIT_ACTIONS)

    def validate(self) -> None:
        _positive(self, ("K", "l1_initial", "l1_max"))
        _nonnegative(self, ("estimate_rate", "speed_bound"))
        _action(self)
        if not np.all(np.isfinite(np.asarray(self.theta_initial, float))):
            raise ValueError(f"theta_initial must be finite, got {self.theta_initial}")
        if self.l1_initial > self.l1_max:
            raise ValueError(f"l1_initial = {self.l1_initial:g} exceeds l1_max = {self.l1_max:g}")


class SelfTuningLaw(LimitedGainsLaw):
    """Self-tuning set-point regulator, Nicosia-Tomei 1993 Theorem 2 (the seed's simulation
    form): u = -l1^ z (1 + q'^T q') + theta^, z = q' + K (q - q_d), theta^' = -Gamma z,
    l1^' = (1 + q'^T q') ||z||^2; effort = u. Gamma = diag(estimate_rate), 1 in the theorem, 0
    holds theta^_i. ``gain`` = [l1^], ``parameter_estimate`` = theta^, ``sliding_variable`` = z.
    The velocity gain l1^ (1 + q'^T q') and l1^ are bounded by the sampled-data limit."""

    name = "self_tuning"
    tunes_gains = True

    def __init__(self, model, gains: SelfTuningGains, dt: float):
        super().__init__(model.n, dt)
        self.limit = SampledDataLimit.of(model, dt)
        self.gain = np.zeros(1)
        self.parameter_estimate = np.zeros(self.n)
        self.set_gains(gains)
        self.reset()

    @classmethod
    def _limited(cls, gains, n, limit):
        """(bound on l1^, warning or None); ValueError when refused."""
        gains.validate()
        for name in ("theta_initial", "estimate_rate"):
            per_joint(name, getattr(gains, name), n)
        limit.check_rate("K", per_joint("K", gains.K, n))
        w = 1.0 + gains.speed_bound ** 2
        bound = min(gains.l1_max, limit.damping_max / w)
        warning = limit.check_damping(
            f"l1_max (1 + speed_bound^2) (speed_bound = {gains.speed_bound:g} rad/s)",
            gains.l1_max * w, gains.limit_action,
            f"l1^ <= {bound:.4g} and l1^ (1 + |q'|^2) <= {limit.damping_max:.4g}")
        return bound, warning

    def set_gains(self, gains) -> None:
        n = self.n
        self._l1_bound, self.warning = self._limited(gains, n, self.limit)
        self._gains = gains
        self._K = per_joint("K", gains.K, n)
        self._Gamma_dt = per_joint("estimate_rate", gains.estimate_rate, n) * self.dt
        self.gain[0] = min(self.gain[0], self._l1_bound)

    def reset(self) -> None:
        self.effort[:] = 0.0
        self.sliding_variable[:] = 0.0
        self.parameter_estimate[:] = per_joint("theta_initial", self.gains.theta_initial, self.n)
        self.reset_gains()

    def reset_gains(self) -> None:
        """l1^ back to l1^(0) (the node's reset service)."""
        self.gain[0] = min(self.gains.l1_initial, self._l1_bound)

    def compute(self, q, dq, q_d, dq_d, ddq_d, applied_effort=None):
        """Theorem 2 (``kernels.self_tuning_step``)."""
        self.gain[0] = kernels.self_tuning_step(
            q, dq, q_d, self._K, self._Gamma_dt, self.dt, self.gain[0], self._l1_bound,
            self.limit.damping_max, self.sliding_variable, self.parameter_estimate, self.effort)
        return self.effort


PID_LAWS = {
    "pid": (PidLaw, PidGains),
    "autotuning_pid": (AutotuningPidLaw, AutotuningPidGains),
    "robust": (RobustLaw, RobustGains),
    "self_tuning": (SelfTuningLaw, SelfTuningGains),
}
"""Law name (the node's ``controller`` parameter) -> (law class, gains dataclass)."""
