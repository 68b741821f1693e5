"""The plan a spec resolves into, and the one loop that runs it: jobs (a sweep's laws, a tune's
baseline, compared laws and trials) x the spec's conditions, one case per pair, each a task on
the engine, as many in flight as the cluster has worker threads (the conditions of one job
spread over the workers).

Every case is recorded in the store as it finishes; a job whose cases are all recorded is done
(``done``: a tune reduces and tells, a sweep has nothing more to do). On ``--resume`` a job's
recorded cases are not run again. A tune's reduction over the conditions of a trial
(``reduced``): each metric and objective by the spec's ``reduce``: ``worst`` = the largest,
``mean``, or quantile q (numpy's ``quantile``, linear interpolation between order statistics).
"""
from __future__ import annotations

import copy
from collections import deque
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from .engine import Engine
from .spec import METRICS, Spec, apply_value
from .store import Store
from .trial import Case, run_case


@dataclass
class Job:
    """One candidate: controller_node parameters ``law`` run at every condition. ``point``: a
    sweep's number of its first case (its cases are the study's points, numbered on), else
    None (a tune's: case records of trial ``trial``)."""

    trial: Any
    law: dict
    values: dict
    label: str
    point: Optional[int] = None

    def case_record(self, index: int, condition: dict) -> dict:
        if self.point is not None:
            return {"trial": self.point + index, "law": self.label, "condition": index,
                    "values": condition}
        return {"kind": "case", "trial": self.trial, "law": self.label, "condition": index,
                "values": condition}


def case_of(spec: Spec, law: dict, condition: dict) -> Case:
    """The run of ``law`` at ``condition`` ({key: value} of ``spec.dimensions``; {} the nominal
    case): the spec's plant, the law and the reference with the condition's values set."""
    plant, law = copy.deepcopy(spec.plant), copy.deepcopy(law)
    dims = spec.dimensions
    for key, value in condition.items():
        dim = dims[key]
        apply_value(plant if dim.node == "plant" else law, dim, value)
    return Case(plant, law, copy.deepcopy(spec.reference), spec.duration, spec.metric)


def reduce_values(values: list, how) -> float:
    """``how``: "worst" (max), "mean" or a quantile q in (0, 1)."""
    if how == "worst":
        return float(np.max(values))
    if how == "mean":
        return float(np.mean(values))
    return float(np.quantile(values, how))


def reduced(spec: Spec, cases: list[dict]) -> dict:
    """A trial's record from its case records (by condition): status ``ok`` when every case is
    (else the first refused or failed case's status and reason, with its condition), each metric
    and the objective reduced, ``objectives`` (the spec's, reduced), ``worst_condition`` (the
    case of the largest objective), wall and CPU time summed over the cases."""
    record = {"status": "ok", "reason": "", "objective": None,
              "wall_s": sum(c.get("wall_s", 0.0) for c in cases),
              "cpu_s": sum(c.get("cpu_s", 0.0) for c in cases),
              "worker": " ".join(sorted({c["worker"] for c in cases if c.get("worker")})),
              "conditions": len(cases)}
    bad = [c for c in cases if c["status"] != "ok"]
    warnings = sorted({c["reason"] for c in cases if c["status"] == "ok" and c.get("reason")})
    if bad:
        where = f" (condition {bad[0]['condition']}: {bad[0]['values']})" if spec.robust else ""
        return {**record, "status": bad[0]["status"], "reason": bad[0]["reason"] + where}
    how = spec.objectives.reduce
    for m in (*METRICS, "objective"):
        record[m] = reduce_values([c[m] for c in cases], how)
    record["objectives"] = [record[n] for n in spec.objectives.names]
    record["worst_condition"] = int(np.argmax([c["objective"] for c in cases]))
    record["reason"] = "; ".join(warnings)
    return record


def run_jobs(spec: Spec, engine: Engine, store: Store, first: list[Job],
             more: Callable[[], Optional[Job]], on_case: Callable[[Job, dict], None],
             done: Callable[[Job, list[dict]], None]) -> None:
    """Run ``first``, then the jobs ``more`` gives (None: no more now), each at every condition;
    ``on_case`` after each case is recorded, ``done`` with a job's case records (by condition)
    once it has them all. New jobs are taken only while fewer cases than the cluster's worker
    threads are in flight and none waits; one case more than the threads is kept submitted, so
    that a freed worker never waits for the next (it waits at the scheduler: QUIET's
    worker-saturation 1.0)."""
    capacity = engine.capacity()
    queue: deque = deque()
    results: dict = {}
    pending: dict = {}
    jobs = deque(first)

    def add(job: Job) -> None:
        results[id(job)] = (job, {})
        for index, condition in enumerate(spec.conditions):
            record = job.case_record(index, condition)
            stored = store.get(record)
            if stored is not None:
                results[id(job)][1][index] = stored
            else:
                queue.append((job, index, record))
        finish(job)

    def finish(job: Job) -> None:
        got = results[id(job)][1]
        if len(got) == len(spec.conditions):
            del results[id(job)]
            done(job, [got[i] for i in range(len(got))])

    def fill() -> list:
        new = []
        while True:
            if queue and len(pending) <= capacity:
                job, index, record = queue.popleft()
                future = engine.submit(run_case, case_of(spec, job.law, record["values"]),
                                       key=f"{spec.name}-{job.trial}-{index}-{id(record)}")
                pending[future] = (job, index, record)
                new.append(future)
                continue
            if queue or len(pending) >= capacity:
                return new
            job = jobs.popleft() if jobs else more()
            if job is None:
                return new
            add(job)

    try:
        futures = fill()
        if not futures:
            return
        for future, result in engine.completed(futures):
            job, index, record = pending.pop(future)
            record = {**record, **result}
            store.add(record)
            on_case(job, record)
            results[id(job)][1][index] = store.get(record)
            finish(job)
            for new in fill():
                engine.add(new)
    except BaseException:
        engine.cancel(pending)
        raise
