"""Finite Fourier series joint paths for excitation (Swevers et al. 1997), plain numpy.

Joint i with N harmonics of the base frequency w_f (period T = 2 pi / w_f):

    q_i(t)  = q_i0 + sum_l [a_il / (w_f l) sin(w_f l t) - b_il / (w_f l) cos(w_f l t)]
    q_i'(t) = sum_l [a_il cos(w_f l t) + b_il sin(w_f l t)]

and every derivative in closed form (``derivative``): the k-th is
``sum_l (w_f l)^(k-1) [a_il cos(theta + (k-1) pi/2) + b_il sin(theta + (k-1) pi/2)]``,
theta = w_f l t. At rest at t = 0 (hence at every multiple of T) means

    q_i'(0) = sum_l a_il = 0,   q_i''(0) = w_f sum_l l b_il = 0,

and starting at q_i0 adds sum_l b_il / l = 0: ``at_rest`` projects drawn coefficients onto
these (the smallest change). ``extremes`` gives a derivative's exact minimum and maximum over a
period (a dense grid, 64 points per period of the highest harmonic, then Newton on the next
derivative), ``scale_to_limits`` the largest factor per joint that keeps the path inside its
position range, velocity and acceleration limits, each shrunk by a margin.
"""
from __future__ import annotations

import math

import numpy as np

GRID_PER_HARMONIC = 64
"""Grid points per period of the highest harmonic where ``extremes`` starts Newton."""


def derivative(t: np.ndarray, a: np.ndarray, b: np.ndarray, w: float, order: int) -> np.ndarray:
    """The ``order``-th derivative of q - q0 at the times ``t`` (one row per joint)."""
    harmonics = w * np.arange(1, a.shape[1] + 1)
    theta = np.multiply.outer(harmonics, np.asarray(t, dtype=float)) + (order - 1) * math.pi / 2
    gain = harmonics ** (order - 1)
    return (a * gain) @ np.cos(theta) + (b * gain) @ np.sin(theta)


def at_rest(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) projected onto sum_l a_l = 0, sum_l l b_l = 0, sum_l b_l / l = 0 per joint:
    q' = q'' = 0 at t = 0 and q(0) = q0."""
    N = a.shape[1]
    if N < 2:
        raise ValueError(f"harmonics must be >= 2, got {N}: with one, a path at rest at its ends "
                         "does not move")
    l = np.arange(1, N + 1, dtype=float)
    C = np.vstack([l, 1.0 / l])
    b_rest = b - (b @ C.T) @ np.linalg.solve(C @ C.T, C)
    return a - a.mean(axis=1, keepdims=True), b_rest


def rest_residual(a: np.ndarray, b: np.ndarray, w: float) -> tuple[np.ndarray, np.ndarray]:
    """(q'(0), q''(0)) per joint."""
    l = np.arange(1, a.shape[1] + 1)
    return a.sum(axis=1), w * (b @ l)


def extremes(a: np.ndarray, b: np.ndarray, w: float, order: int,
             iterations: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of the ``order``-th derivative of q - q0 over a period, per joint: the grid's
    values, each refined by Newton on the next derivative where it stays within a grid step."""
    N = a.shape[1]
    steps = GRID_PER_HARMONIC * N
    period = 2 * math.pi / w
    h = period / steps
    t = np.arange(steps) * h
    grid = derivative(t, a, b, w, order)
    T = np.broadcast_to(t, grid.shape).copy()
    for _ in range(iterations):
        slope = _rows(T, a, b, w, order + 1)
        curve = _rows(T, a, b, w, order + 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(curve != 0, slope / curve, 0.0)
        T = T - np.clip(step, -h, h)
    near = np.abs(T - t) <= h
    refined = np.where(near, _rows(T, a, b, w, order), grid)
    values = np.concatenate([grid, refined], axis=1)
    return values.min(axis=1), values.max(axis=1)


def _rows(T: np.ndarray, a: np.ndarray, b: np.ndarray, w: float, order: int) -> np.ndarray:
    """The derivative of joint i at its own times T[i]."""
    return np.vstack([derivative(T[i], a[i:i + 1], b[i:i + 1], w, order)[0] for i in range(len(a))])


def scale_to_limits(a, b, w, center, lower, upper, velocity, acceleration, margin) -> np.ndarray:
    """The largest factor s_i per joint such that q0 + s_i (q_i - q_i0) stays in the middle
    ``margin`` of [lower, upper] and |s_i q_i'| <= margin velocity, |s_i q_i''| <= margin
    acceleration (infinite limits bind nothing)."""
    mid, half = (upper + lower) / 2, (upper - lower) / 2
    low, high = mid - margin * half, mid + margin * half
    lo, hi = extremes(a, b, w, 0)
    bounds = [_ratio(high - center, hi), _ratio(center - low, -lo)]
    for order, limit in ((1, velocity), (2, acceleration)):
        d_lo, d_hi = extremes(a, b, w, order)
        bounds.append(_ratio(margin * limit, np.maximum(-d_lo, d_hi)))
    scale = np.min(bounds, axis=0)
    if np.any(~np.isfinite(scale)):
        j = int(np.flatnonzero(~np.isfinite(scale))[0])
        raise ValueError(f"joint {j}: no finite limit bounds its path (give a position range, a "
                         "velocity or an acceleration limit)")
    return scale


def _ratio(room: np.ndarray, peak: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(peak > 0, room / peak, np.inf)
