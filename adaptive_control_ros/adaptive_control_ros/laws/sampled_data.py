"""The sampled-data stability limit every law is checked against (one check for every law).

The PID family: each law's effort is ``-d (q~' + lambda q~)`` plus slower integral terms,
with a velocity gain ``d`` (N m s/rad, per joint, growing with K^, the speed or l1^). Held over
a control period T on an inertia m, the loop ``m x'' = -d (x' + lambda x)`` is stable exactly
when ``d T / m < 2`` and ``lambda T < 2`` (Jury test of its discrete characteristic polynomial
``z^2 - (2 - dT/m - lambda d T^2/2m) z + 1 - dT/m + lambda d T^2/2m``). The worst mode has the
smallest eigenvalue of M(q) over the workspace, so the laws accept gains up to
``LIMIT_FRACTION`` of ``d_max = 2 lambda_min(M) / T`` and ``lambda_max = 2 / T``. The integral
terms (KI, theta^') are left out of the limit: they act on a time scale far slower than T.

The Slotine-Li laws (laws.adaptive): the effort ``-KD s`` held over T gives
``s_{k+1} = (I - T M(q)^-1 KD) s_k``, stable when ``T rho(M^-1 KD) < 2``; with KD diagonal,
``rho(M^-1 KD) = 1 / lambda_min(KD^-1/2 M KD^-1/2)``, searched over the joint ranges as for the
PID family, and KD is accepted up to the same ``LIMIT_FRACTION`` of the boundary.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import disk_memo
from ..model import robot_model

LIMIT_FRACTION = 0.9
"""Gains are accepted up to this fraction of the sampled-data stability boundary."""
LIMIT_ACTIONS = ("refuse", "clamp")


@lru_cache(maxsize=64)
def smallest_inertia(model, samples: int = 256, seed: int = 0, scale: tuple | None = None) -> float:
    """Smallest eigenvalue of M(q) (of S M(q) S with S = diag(scale), when given) over the joint
    ranges (hinges without range: [-pi, pi]): the minimum over random configurations, refined
    by Nelder-Mead from the best four. From ``disk_memo`` when an earlier process searched the
    same model (Pinocchio's serialisation of it) with the same arguments."""
    found = disk_memo.memo(
        "smallest_inertia", (model.model.saveToString(), repr((samples, seed, scale))),
        (Path(__file__), Path(robot_model.__file__)),
        lambda: {"inertia": np.float64(_search(model, samples, seed, scale))})
    return float(found["inertia"])


def _search(model, samples: int, seed: int, scale: tuple | None) -> float:
    from scipy.optimize import minimize  # here: a process that finds it in disk_memo never loads it
    lo = np.maximum(model.model.lowerPositionLimit, -np.pi)
    hi = np.minimum(model.model.upperPositionLimit, np.pi)
    rng = np.random.default_rng(seed)
    configs = np.vstack([np.zeros(model.n), rng.uniform(lo, hi, (samples, model.n))])
    outer = None if scale is None else np.outer(scale, scale)

    def lam(q):
        M = model.mass_matrix(np.clip(q, lo, hi))
        return np.linalg.eigvalsh(M if outer is None else M * outer)[0]

    values = np.array([lam(q) for q in configs])
    best = min(values.min(), *(minimize(lam, configs[i], method="Nelder-Mead").fun
                               for i in np.argsort(values)[:4]))
    return float(best)


@dataclass(frozen=True)
class SampledDataLimit:
    """The largest velocity gain and error rate a law may use on ``model`` at period ``dt``."""

    inertia: float
    dt: float

    @classmethod
    def of(cls, model, dt: float) -> "SampledDataLimit":
        if not dt > 0:
            raise ValueError(f"control period must be positive, got {dt}")
        return cls(smallest_inertia(model), dt)

    @property
    def damping_max(self) -> float:
        """``LIMIT_FRACTION * 2 lambda_min(M) / T`` (N m s/rad)."""
        return LIMIT_FRACTION * 2.0 * self.inertia / self.dt

    @property
    def rate_max(self) -> float:
        """``LIMIT_FRACTION * 2 / T`` (1/s): bound on Kp, k or K."""
        return LIMIT_FRACTION * 2.0 / self.dt

    def explain(self) -> str:
        return (f"{LIMIT_FRACTION:g} x 2 lambda_min(M) / T with lambda_min(M) = "
                f"{self.inertia:.4g} kg m^2 over the workspace and T = {self.dt:g} s")

    def check_rate(self, name: str, values: np.ndarray) -> None:
        if np.max(values) >= self.rate_max:
            raise ValueError(
                f"{name} = {np.max(values):g} 1/s is beyond the sampled-data limit "
                f"{self.rate_max:.4g} 1/s ({LIMIT_FRACTION:g} x 2 / T, T = {self.dt:g} s): "
                "the held-torque loop would be unstable; lower it or shorten the control period"
            )

    def check_damping(self, what: str, worst: float, action: str, clamped: str) -> str | None:
        """Refuse (ValueError) or, with action "clamp", return the warning for a worst-case
        velocity gain ``worst`` beyond ``damping_max``; None when within the limit."""
        if worst <= self.damping_max:
            return None
        text = (f"{what} = {worst:.4g} N m s/rad exceeds the sampled-data limit "
                f"{self.damping_max:.4g} N m s/rad ({self.explain()})")
        if action == "refuse":
            raise ValueError(text + "; lower the gains, shorten the control period or set "
                             "limit_action to clamp")
        return text + f"; clamped: {clamped}"


def check_feedback_gain(name: str, kd: np.ndarray, model, dt: float) -> None:
    """Refuse (ValueError) a diagonal feedback gain KD with ``T rho(M^-1 KD)`` beyond
    ``LIMIT_FRACTION`` of 2 anywhere in the joint ranges (the Slotine-Li laws' ``-KD s``)."""
    if not dt > 0:
        raise ValueError(f"control period must be positive, got {dt}")
    worst = dt / smallest_inertia(model, scale=tuple(float(v) ** -0.5 for v in kd))
    if worst >= LIMIT_FRACTION * 2.0:
        raise ValueError(
            f"{name}: T max eig(M^-1 KD) = {worst:.3g} over the joint ranges is beyond the "
            f"sampled-data stability limit {LIMIT_FRACTION:g} x 2 at control period {dt:g} s "
            "(lower KD or the period)"
        )
