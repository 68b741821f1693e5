"""A sweep: every law at every condition of the spec (its grid times its random samples, see
``spec.random_samples``), nothing optimised. Points are numbered law by law, then condition by
condition (the grid's first key slowest, the samples fastest).
"""
from __future__ import annotations

from .engine import Engine, Progress
from .plan import Job, case_of, run_jobs
from .spec import Spec
from .store import Store
from .trial import Case


def sweep_jobs(spec: Spec) -> list[Job]:
    k = len(spec.conditions)
    return [Job(label, law, {}, label, point=i * k) for i, (label, law) in enumerate(spec.laws)]


def sweep_points(spec: Spec) -> list[dict]:
    """[{"trial": i, "law": label, "condition": j, "values": {key: value}}] of every point."""
    return [job.case_record(j, c) for job in sweep_jobs(spec)
            for j, c in enumerate(spec.conditions)]


def point_case(spec: Spec, point: dict) -> Case:
    return case_of(spec, dict(spec.laws)[point["law"]], point["values"])


def run_sweep(spec: Spec, engine: Engine, store: Store) -> None:
    """Run every point not in ``store`` yet; each record goes to the store as it finishes."""
    total = len(spec.laws) * len(spec.conditions)
    progress = Progress(total, sum(store.get(p) is not None for p in sweep_points(spec)),
                        spec.name)
    try:
        run_jobs(spec, engine, store, sweep_jobs(spec), lambda: None,
                 lambda job, record: progress.update(record.get("objective")),
                 lambda job, cases: None)
    finally:
        progress.close()
