"""A trial's metrics, from the in-process log or from a bag of the same run.

Samples k = 0 .. N-1 at t_k = k T (N T = duration): e_k = q_k - q_d(t_k) (m or rad per joint),
u_k the effort held over [t_k, t_k + T]. Over the window t0 <= t_k < T1:
- rms_position_error = sqrt(mean_k |e_k|^2)  (|.| the Euclidean norm over the joints);
- max_position_error = max_k max_j |e_kj|;
- rms_effort = sqrt(mean_k |u_k|^2);
- rms_effort_rate = sqrt(mean_k |u_k - u_{k-1}|^2) / T over consecutive samples of the window
  (the effort's rate of change, N/s and N m/s mixed as the joints are);
and over the whole run settling_time = t_{k+1} of the last sample k with max_j |e_kj| >= the
threshold (0 when none is; the duration when the last sample is above it). The objective is
sum_i w_i metric_i with the spec's weights.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from .spec import METRICS, Metric


def metrics_of(t: np.ndarray, error: np.ndarray, effort: np.ndarray, metric: Metric,
               duration: float, period: float) -> dict[str, float]:
    """The metrics of samples ``t`` (N), ``error`` (N x n) and ``effort`` (N x n)."""
    t0, t1 = metric.window
    k = np.rint(t / period).astype(np.int64)
    inside = (k >= int(round(t0 / period))) & (k < int(round(t1 / period)))
    e, u = error[inside], effort[inside]
    above = np.flatnonzero(np.abs(error).max(axis=1) >= metric.settling_threshold)
    settling = 0.0 if above.size == 0 else min(duration, (k[above[-1]] + 1) * period)
    du = np.diff(u, axis=0) / period
    return {
        "rms_position_error": float(np.sqrt(np.mean(np.sum(e * e, axis=1)))),
        "max_position_error": float(np.abs(e).max()),
        "rms_effort": float(np.sqrt(np.mean(np.sum(u * u, axis=1)))),
        "rms_effort_rate": float(np.sqrt(np.mean(np.sum(du * du, axis=1)))) if len(du) else 0.0,
        "settling_time": float(settling),
    }


def objective(values: dict[str, float], metric: Metric) -> float:
    """sum_i w_i metric_i."""
    return float(sum(w * values[name] for name, w in metric.weights.items() if w))


def metrics_of_log(log, metric: Metric, duration: float, period: float) -> dict[str, float]:
    """From the runner's ``LoopLog``."""
    return metrics_of(log.t, log.position_error, log.effort, metric, duration, period)


def metrics_of_bag(bag: Path | str, joints: list[str], metric: Metric, duration: float,
                   period: float) -> dict[str, float]:
    """From a bag of the same run on the ROS graph (adaptive_control_ros.recording.bag_reader via
    analysis.load_run): the error of every state stamp t_k < duration paired with its
    reference, the effort u_k the applied effort the plant reports with the state of t_{k+1}."""
    from ..recording.analysis import load_run

    run = load_run(bag, "confirmation", joints)
    steps = int(round(duration / period))
    k, first = np.unique(np.rint(run.t / period).astype(np.int64), return_index=True)
    keep = first[k < steps]  # a re-announced state counts once
    if keep.size != steps:
        raise ValueError(f"{bag}: {keep.size} paired states below {duration} s, expected {steps}")
    k_state = np.rint(run.t_state / period).astype(np.int64)
    by_stamp = dict(zip(k_state.tolist(), range(k_state.size)))
    missing = [i for i in range(1, steps + 1) if i not in by_stamp]
    if missing:
        raise ValueError(f"{bag}: no state of stamps {missing[:5]}... for the efforts")
    effort = run.effort[[by_stamp[i] for i in range(1, steps + 1)]]
    return metrics_of(run.t[keep], run.position_error[keep], effort, metric, duration, period)


def largest_difference(a: dict[str, float], b: dict[str, float],
                       names: Optional[tuple] = None) -> float:
    """max_i |a_i - b_i| / max(1, |b_i|) over the metrics: absolute for metrics below 1 (the
    errors, in m and rad), relative above (an effort rate of 139 N m/s is (u_k - u_{k-1}) / T,
    which multiplies the efforts' last-digit differences by 1 / T = 1000: 6.6e-8 absolute on the
    UR5, 4.7e-10 relative)."""
    return max(abs(a[n] - b[n]) / max(1.0, abs(b[n])) for n in (names or METRICS))
