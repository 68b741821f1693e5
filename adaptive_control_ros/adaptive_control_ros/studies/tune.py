"""A tune: Optuna's sampler over the spec's gains (ask-and-tell), each trial a job of the plan
(``plan.run_jobs``: one case per condition, the cases spread over the workers), told the
reduction of its cases: one value, or one per objective of a multi-objective tune.

The sampler is ``TPESampler(seed=seed + trials already in the study, constant_liar=True)``
(trials in flight are not proposed twice), or ``NSGAIISampler(population_size, seed=...)``
with ``sampler: nsga2``; the Optuna study lives
in ``DIR/optuna.journal`` (JournalStorage), the trial records in ``DIR/trials.jsonl``. A trial
is recorded before it is told to Optuna, so on ``--resume`` a trial left running is told from
its record when it finished, else run again with its sampled values (those a kill inside
``ask`` left unsampled are sampled then): none is repeated, none lost. SIGINT waits for the
journal write in progress (``uninterrupted``). Refused gains (the
law's ``validate_gains``) are recorded and told as FAIL without running; so is a failed
(diverged) run. The spec's own gains run once as trial "baseline",
each law of ``tune.compare`` once as trial "compare:NAME".
"""
from __future__ import annotations

import copy
import signal
import threading
from contextlib import contextmanager
from typing import Iterator, Optional

import optuna
from optuna.distributions import FloatDistribution
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

from ..build import GainsRefused, as_kind, check_gains, gain_fields, law_gain_values
from .engine import Engine, Progress
from .plan import Job, reduced, run_jobs
from .spec import Spec, apply_value
from .store import Store

BASELINE = "baseline"


def compare_key(label: str) -> str:
    """The trial id of a law run once for comparison."""
    return f"compare:{label}"


def distributions(spec: Spec) -> dict:
    return {d.key: FloatDistribution(d.low, d.high, log=d.log) for d in spec.space}


def full_law(spec: Spec) -> dict:
    """The baseline law's parameters with every gain present (defaults filled in)."""
    _, _, _, gains = law_gain_values(spec.law)
    return {**spec.law, **gains}


def trial_law(spec: Spec, base: dict, values: dict) -> dict:
    law = copy.deepcopy(base)
    for d in spec.space:
        apply_value(law, d, float(values[d.key]))
    return law


def open_study(spec: Spec, store: Store) -> optuna.Study:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(str(store.out / "optuna.journal")))
    existing = 0
    if spec.name in [s.study_name for s in optuna.get_all_study_summaries(storage)]:
        existing = len(optuna.load_study(study_name=spec.name, storage=storage).trials)
    objectives = spec.objectives
    if objectives.sampler == "nsga2":
        sampler = optuna.samplers.NSGAIISampler(population_size=objectives.population,
                                                seed=spec.seed + existing)
    else:
        sampler = optuna.samplers.TPESampler(seed=spec.seed + existing, constant_liar=True)
    return optuna.create_study(study_name=spec.name, storage=storage, sampler=sampler,
                               directions=["minimize"] * len(objectives.names),
                               load_if_exists=True)


def run_tune(spec: Spec, engine: Engine, store: Store) -> optuna.Study:
    """Run the baseline, the compared laws and ``spec.trials`` trials (those not finished yet),
    each at every condition of the spec."""
    with uninterrupted():
        study = open_study(spec, store)
    base = full_law(spec)
    law_type, gains_type, robot, _ = law_gain_values(base)
    kinds = {f.name: f.kind for f in gain_fields(gains_type, robot.n)}
    dt = float(base.get("control_period", 0.001))
    space = distributions(spec)
    total = spec.trials + 1 + len(spec.compare)
    done = (sum(1 for t in study.trials if t.state.is_finished()) + (BASELINE in store)
            + sum(compare_key(label) in store for label, _ in spec.compare))
    progress = Progress(total, min(done, total), spec.name)

    def finish(job: Job, cases: list[dict]) -> None:
        record_trial(job, reduced(spec, cases))

    def record_trial(job: Job, outcome: dict) -> None:
        record = {**outcome, "trial": job.trial, "law": job.label, "values": job.values}
        with uninterrupted():
            store.add(record)
            if isinstance(job.trial, int):  # not the baseline, a law compared
                tell(study, job.trial, record)
        progress.update(record.get("objective"))

    def job_of(number, values: dict) -> Optional[Job]:
        """The trial's job, or None when its gains are refused (recorded, never run)."""
        law = trial_law(spec, base, values)
        try:
            check_gains(law_type, gains_type, robot,
                        {n: as_kind(k, law[n]) for n, k in kinds.items()}, dt)
        except GainsRefused as err:
            record_trial(Job(number, law, values, base.get("controller", "")),
                         {"status": "refused", "reason": str(err), "worker": "",
                          "objective": None, "wall_s": 0.0, "cpu_s": 0.0})
            return None
        return Job(number, law, values, base.get("controller", ""))

    def more() -> Optional[Job]:
        """Trials asked of Optuna until one runs or the budget is spent."""
        while len(study.trials) < spec.trials:
            with uninterrupted():
                trial = study.ask(space)
            job = job_of(trial.number, dict(trial.params))
            if job is not None:
                return job
        return None

    first = []
    if BASELINE not in store:
        first.append(Job(BASELINE, base, {d.key: _baseline_value(base, d) for d in spec.space},
                         base.get("controller", "")))
    for label, law in spec.compare:  # other laws, run once each
        if compare_key(label) not in store:
            first.append(Job(compare_key(label), copy.deepcopy(law), {}, label))
    for t in study.trials:  # left running by a stopped study
        if t.state != TrialState.RUNNING:
            continue
        with uninterrupted():
            if t.number in store:  # finished, not told
                tell(study, t.number, store.records[str(t.number)])
                continue
            values = resumed_values(study, t, space)
        job = job_of(t.number, values)
        if job is not None:
            first.append(job)
    try:
        run_jobs(spec, engine, store, first, more, lambda job, record: None, finish)
    finally:
        progress.close()
    return study


def tell(study: optuna.Study, number: int, record: dict) -> None:
    if record["status"] == "ok":
        study.tell(number, record["objectives"])
    else:
        study.tell(number, state=TrialState.FAIL)


@contextmanager
def uninterrupted() -> Iterator[None]:
    """SIGINT held back until the block is done, then delivered (KeyboardInterrupt). Optuna's
    journal writes are not safe to interrupt: seen, a KeyboardInterrupt inside the journal
    lock's release turned into a FileNotFoundError; inside ``ask``, a trial created without
    its values. Only in the main thread (signal handlers live there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught and callable(previous):
        previous(signal.SIGINT, caught[0])


def resumed_values(study: optuna.Study, frozen, space: dict) -> dict:
    """The values of a trial left running by a stopped study. A study killed inside
    ``study.ask`` leaves a trial created before all its values were stored: those missing are
    sampled now, by the same sampler."""
    values = dict(frozen.params)
    missing = [key for key in space if key not in values]
    if missing:
        trial = optuna.trial.Trial(study, frozen._trial_id)
        for key in missing:
            d = space[key]
            values[key] = trial.suggest_float(key, d.low, d.high, log=d.log)
    return values


def _baseline_value(base: dict, d) -> float:
    value = base[d.name]
    return float(value[d.index] if d.index is not None else
                 (value[0] if isinstance(value, list) else value))
