"""One case: one in-process closed-loop run (adaptive_control_ros.runner) of node parameters,
on whichever Dask worker the scheduler gives it (or in this process).

Status: ``ok`` (metrics and objective; ``reason`` the law's warning where it clamped the gains
to the sampled-data limit, ``limit_action: clamp``), ``refused`` (the law's ``validate_gains``
or a gain's range refused the gains: never run), ``failed`` (MuJoCo diverged, the law gave a
non-finite effort, or |e_j| passed the spec's ``diverged_above``). Neither raises: a study goes on.
"""
from __future__ import annotations

import os
import socket
import time
from dataclasses import dataclass

import numpy as np

from ..build import GainsRefused, build_law, build_plant, build_reference
from ..runner import run_closed_loop
from .metrics import metrics_of_log, objective
from .spec import Metric


@dataclass(frozen=True)
class Case:
    """What a worker needs for one run: the three nodes' parameters, duration and metric."""

    plant: dict
    law: dict
    reference: dict
    duration: float
    metric: Metric


def _worker_address() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return f"in-process:{socket.gethostname()}:{os.getpid()}"


def run_case(case: Case, keep_log: bool = False) -> dict:
    """Run ``case``; the record of its outcome (and the LoopLog with ``keep_log``)."""
    t_start, cpu_start = time.perf_counter(), time.process_time()
    record = {"status": "ok", "reason": "", "worker": _worker_address(), "objective": None}
    try:
        law = build_law(case.law)
    except GainsRefused as err:
        return {**record, "status": "refused", "reason": str(err), "wall_s": 0.0, "cpu_s": 0.0}
    plant = build_plant(case.plant)
    reference = build_reference(case.reference)
    log = None
    try:
        log = run_closed_loop(plant, law, reference, case.duration)
    except (RuntimeError, ValueError, FloatingPointError) as err:  # SimulationDiverged, NaN effort
        record.update(status="failed", reason=f"{type(err).__name__}: {err}")
    if log is not None:
        record["reason"] = law.warning or ""
        values = metrics_of_log(log, case.metric, case.duration, plant.control_period)
        record.update(values)
        worst = float(np.abs(log.position_error).max())
        if not np.isfinite(worst) or worst > case.metric.diverged_above:
            record.update(status="failed", reason=f"diverged: max |e| = {worst:.3g} > "
                                                  f"{case.metric.diverged_above}")
        else:
            record["objective"] = objective(values, case.metric)
    record["wall_s"] = time.perf_counter() - t_start
    record["cpu_s"] = time.process_time() - cpu_start  # below wall_s on a loaded machine
    if keep_log:
        record["log"] = log
    return record
