"""In-process closed loop: plant, reference, optional observer and control law in one Python
loop, without ROS; the same objects the nodes wrap, in the same order as the lockstep graph.

At sample k (sim time t_k = k T, as the nodes read the stamp of k T in integer nanoseconds:
``stamp_times``, so that the reference is evaluated at the same float on both and an in-process
run equals the lockstep graph's bit for bit): the plant's state (q_k, q'_k) and the effort applied over the
previous period, the reference (q_d, q_d', q_d'')(t_k), the law's effort u_k, then the plant
holds the command of u_k over [t_k, t_k + T]: u_k / gear per actuator
(``model.transmission.Transmission``, the conversion controller_node sends too).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from numba import njit

from .model.transmission import Transmission

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class LoopLog:
    """Per-sample arrays of a run (rows = samples); ``warning``: the law's warning for the
    gains it ran with (``law.warning``: accepted but clamped to the sampled-data limit with
    ``limit_action: clamp``, as the node logs it), None when there was none."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    effort: np.ndarray
    parameter_estimate: np.ndarray
    gain: np.ndarray
    extra: dict = field(default_factory=dict)
    warning: Optional[str] = None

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

    ``reference`` is a ``Schedule`` or generator (its ``into`` writes the log's rows) or any
    callable of the time returning (q_d, q_d', q_d''). ``joint_names`` are the law's joints
    (default: the plant's actuated joints); they must be the plant's actuated joints in actuator
    order. ``observer``, if given, has ``update(q_measured, applied_effort) -> (q_hat, dq_hat)``
    and replaces the true state.
    """
    names = joint_names or plant.actuated_names
    if list(names) != list(plant.actuated_names):
        raise ValueError(f"law joints {names} must be the plant's actuated joints {plant.actuated_names}")
    idx = np.array([plant.joint_names.index(nm) for nm in names], dtype=np.int64)
    steps = int(round(duration / plant.control_period))
    n = len(idx)
    estimate, gain = law.parameter_estimate, law.gain
    log = LoopLog(
        t=stamp_times(plant.steps, steps, plant.control_period),  # the stamps of plant.time
        q=np.zeros((steps, n)), dq=np.zeros((steps, n)),
        q_d=np.zeros((steps, n)), dq_d=np.zeros((steps, n)), effort=np.zeros((steps, n)),
        parameter_estimate=np.zeros((steps, estimate.size)), gain=np.zeros((steps, gain.size)),
        warning=law.warning,
    )
    # The arrays a step writes are allocated here: the log (the law gets the state's and the
    # reference's rows of it, each written once), the applied effort and q_d'' buffers, the
    # transmission's command; the plant's arrays are viewed and the bound methods looked up
    # once. A step is three compiled calls of the runner's (the state read, the record, the
    # command), the reference's, the law's and the plant's.
    compute, step = law.compute, plant.step
    command = Transmission(names, plant.model.actuator_gear[:, 0], label=plant.path.name).command
    write_reference = reference.into if hasattr(reference, "into") else _writer(reference)
    position, velocity, applied_all = plant.position, plant.velocity, plant.applied_effort
    applied, ddq_d = np.zeros(n), np.zeros(n)
    measured, update = (None, None) if observer is None else (plant.measured_position, observer.update)
    for k, t, q, dq, q_d, dq_d in zip(range(steps), log.t.tolist(), log.q, log.dq, log.q_d, log.dq_d):
        read_state(position, velocity, applied_all, idx, q, dq, applied)
        if update is not None:
            q, dq = update(measured()[idx], applied.copy())
        write_reference(t, q_d, dq_d, ddq_d)
        u = compute(q, dq, q_d, dq_d, ddq_d, applied)
        record(k, u, estimate, gain, log.effort, log.parameter_estimate, log.gain)
        step(command(u))
    return log


def stamp_times(first_step: int, steps: int, period: float) -> np.ndarray:
    """The sim times of steps ``first_step ..`` as every node reads their stamps: ``k x period``
    in integer nanoseconds, then ``sec + 1e-9 nanosec`` (``layouts.stamp_seconds``). ``k T`` in
    floating point differs from it by one ulp at about 29 % of the steps of T = 1 ms, which the
    gains of an arm's law turn into 1e-12 N m."""
    period_ns = int(round(period * 1e9))
    ns = (first_step + np.arange(steps, dtype=np.int64)) * period_ns
    return (ns // 1_000_000_000).astype(np.float64) + (ns % 1_000_000_000) * 1e-9


def _writer(reference: Reference):
    """``into`` of a plain reference callable: its (q_d, q_d', q_d'') copied into the rows."""
    def into(t, q_d, dq_d, ddq_d):
        q_d[:], dq_d[:], ddq_d[:] = reference(t)
    return into


@njit(cache=True)
def read_state(position, velocity, applied_all, idx, q, dq, applied):
    """q, q' and the applied effort of the law's joints ``idx`` from the plant's arrays."""
    for i in range(idx.shape[0]):
        q[i], dq[i], applied[i] = position[idx[i]], velocity[idx[i]], applied_all[idx[i]]


@njit(cache=True)
def record(k, effort, estimate, gain, effort_log, estimate_log, gain_log):
    """Row k of the effort, estimate and gain logs."""
    effort_log[k] = effort
    estimate_log[k] = estimate
    gain_log[k] = gain
