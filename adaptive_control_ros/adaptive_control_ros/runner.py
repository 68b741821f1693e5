"""In-process closed loop: plant, reference, optional observer and control law in one Python
loop, without ROS; the same objects the nodes wrap, in the same order as the lockstep graph.

At sample k (sim time t_k = k T): the plant's state (q_k, q'_k) and the effort applied over the
previous period, the reference (q_d, q_d', q_d'')(t_k), the law's effort u_k, then the plant
holds u_k over [t_k, t_k + T].
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from numba import njit

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class LoopLog:
    """Per-sample arrays of a run (rows = samples)."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    effort: np.ndarray
    parameter_estimate: np.ndarray
    gain: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def position_error(self) -> np.ndarray:
        return self.q - self.q_d


def run_closed_loop(
    plant,
    law,
    reference: Reference,
    duration: float,
    joint_names: Optional[list[str]] = None,
    observer=None,
) -> LoopLog:
    """Run ``law`` on ``plant`` for ``duration`` seconds of sim time and log every sample.

    ``joint_names`` are the law's joints (default: the plant's actuated joints); they must be
    the plant's actuated joints in actuator order. ``observer``, if given, has
    ``update(q_measured, applied_effort) -> (q_hat, dq_hat)`` and replaces the true state.
    """
    names = joint_names or plant.actuated_names
    if list(names) != list(plant.actuated_names):
        raise ValueError(f"law joints {names} must be the plant's actuated joints {plant.actuated_names}")
    idx = np.array([plant.joint_names.index(nm) for nm in names], dtype=np.int64)
    steps = int(round(duration / plant.control_period))
    n, p, g = len(idx), law.parameter_estimate.size, law.gain.size
    log = LoopLog(
        t=np.zeros(steps), q=np.zeros((steps, n)), dq=np.zeros((steps, n)),
        q_d=np.zeros((steps, n)), dq_d=np.zeros((steps, n)), effort=np.zeros((steps, n)),
        parameter_estimate=np.zeros((steps, p)), gain=np.zeros((steps, g)),
    )
    # The plant's state is read once per sample by one compiled call, into the log's rows; the
    # law gets those rows (fresh arrays, written once) and the applied effort in a buffer; the
    # plant's arrays are viewed and the step's bound methods looked up once.
    compute, step = law.compute, plant.step
    position, velocity, applied_all = plant.position, plant.velocity, plant.applied_effort
    applied = np.zeros(n)
    measured, update = (None, None) if observer is None else (plant.measured_position, observer.update)
    has_estimate, has_gain = p > 0, g > 0
    for k in range(steps):
        t = plant.time
        q, dq = log.q[k], log.dq[k]
        read_state(position, velocity, applied_all, idx, q, dq, applied)
        if update is not None:
            q, dq = update(measured()[idx], applied.copy())
        q_d, dq_d, ddq_d = reference(t)
        u = compute(q, dq, q_d, dq_d, ddq_d, applied)
        log.t[k] = t
        log.q_d[k], log.dq_d[k], log.effort[k] = q_d, dq_d, u
        if has_estimate:
            log.parameter_estimate[k] = law.parameter_estimate
        if has_gain:
            log.gain[k] = law.gain
        step(u)
    return log


@njit(cache=True)
def read_state(position, velocity, applied_all, idx, q, dq, applied):
    """q, q' and the applied effort of the law's joints ``idx`` from the plant's arrays."""
    for i in range(idx.shape[0]):
        q[i], dq[i], applied[i] = position[idx[i]], velocity[idx[i]], applied_all[idx[i]]
