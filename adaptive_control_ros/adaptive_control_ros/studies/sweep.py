"""A sweep: every point of laws x grid x random samples run, nothing optimised.

Points are ordered law by law, then the grid (the product of its lists, the first key slowest),
then the random samples: ``samples`` draws from numpy ``default_rng(seed)``, uniform in
[low, high] (log-uniform with ``log``; integers with ``integer``), the same draws for every law
and grid point (common random numbers).
"""
from __future__ import annotations

import copy
import itertools

import numpy as np

from .engine import Engine, Progress
from .spec import Spec, apply_value
from .store import Store
from .trial import Case, run_case


def random_samples(spec: Spec) -> list[dict]:
    rng = np.random.default_rng(spec.sample_seed)
    samples = []
    for _ in range(spec.samples):
        sample = {}
        for d in spec.ranges:
            if d.integer:
                sample[d.key] = int(rng.integers(int(d.low), int(d.high) + 1))
            elif d.log:
                sample[d.key] = float(np.exp(rng.uniform(np.log(d.low), np.log(d.high))))
            else:
                sample[d.key] = float(rng.uniform(d.low, d.high))
        samples.append(sample)
    return samples


def sweep_points(spec: Spec) -> list[dict]:
    """[{"trial": i, "law": label, "values": {key: value}}] of every point."""
    grid = [dict(zip([d.key for d in spec.grid], combo))
            for combo in itertools.product(*[d.values for d in spec.grid])] or [{}]
    samples = random_samples(spec) or [{}]
    points = []
    for label, _ in spec.laws:
        for g in grid:
            for s in samples:
                points.append({"trial": len(points), "law": label, "values": {**g, **s}})
    return points


def point_case(spec: Spec, point: dict) -> Case:
    plant = copy.deepcopy(spec.plant)
    dims = {d.key: d for d in spec.grid + spec.ranges}
    for key, value in point["values"].items():
        apply_value(plant, dims[key], value)
    law = dict(spec.laws)[point["law"]]
    return Case(plant, copy.deepcopy(law), copy.deepcopy(spec.reference), spec.duration,
                spec.metric)


def run_sweep(spec: Spec, engine: Engine, store: Store) -> None:
    """Run every point not in ``store`` yet; each record goes to the store as it finishes."""
    todo = [p for p in sweep_points(spec) if p["trial"] not in store]
    total = len(sweep_points(spec))
    progress = Progress(total, total - len(todo), spec.name)
    queue = iter(todo)
    pending = {}

    def submit_next() -> bool:
        point = next(queue, None)
        if point is None:
            return False
        future = engine.submit(run_case, point_case(spec, point),
                               key=f"{spec.name}-point-{point['trial']}-{id(point)}")
        pending[future] = point
        return True

    try:
        first = []
        for _ in range(engine.capacity() + 1):
            if submit_next():
                first.append(next(reversed(pending)))
        for future, record in engine.completed(first):
            point = pending.pop(future)
            store.add({**point, **record})
            progress.update(record.get("objective"))
            if submit_next():
                engine.add(next(reversed(pending)))
    except BaseException:
        engine.cancel(pending)
        raise
    finally:
        progress.close()
