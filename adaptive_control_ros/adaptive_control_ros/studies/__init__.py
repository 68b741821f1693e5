"""Studies: gain tuning (Optuna; robust over conditions, one or several objectives) and sweeps
over plant and law conditions, from one YAML spec (``spec``, resolved once into the plan of
cases: ``plan``), each case an in-process run on a Dask worker (``engine``). No rclpy here;
the tune's confirmation runs the ROS graph through scripts/studies/confirm.sh.

From a notebook::

    from adaptive_control_ros.studies import run_study
    summary = run_study("scripts/studies/tune_tr_composite.yaml", "results/tune", workers=2)

``scripts/study.sh`` is the same from the command line (``python -m
adaptive_control_ros.studies``).
"""
from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Optional

from .engine import Engine
from .outputs import (best_record, sweep_figures, sweep_summary, tune_figures, tune_summary,
                      write_best_yaml, write_json, write_trials_csv)
from .plan import case_of
from .spec import Spec, SpecError, load_spec
from .store import Store, StoreError
from .sweep import run_sweep
from .trial import run_case
from .tune import full_law, run_tune, trial_law

__all__ = ["run_study", "load_spec", "SpecError", "StoreError", "Spec"]


def run_study(spec: Spec | str | Path, out: str | Path, workers: Optional[int] = None,
              scheduler: Optional[str] = None, security=None, trials: Optional[int] = None,
              resume: bool = False, confirm: bool = True, isolate: bool = True,
              dashboard: Optional[str] = None, engine: Optional[Engine] = None) -> dict:
    """Run a study into ``out``; its summary (also DIR/summary.json). An interrupted study
    (KeyboardInterrupt) writes the outputs of what finished and re-raises. ``engine``: an open
    ``Engine`` to run on (several studies on one cluster), else one is opened and closed."""
    if not isinstance(spec, Spec):
        spec = load_spec(spec, trials)
    elif trials is not None:
        spec.trials = trials
    out = Path(out).resolve()  # the confirmation's scripts run in folders of their own
    text = spec.text + (f"\n# trials: {spec.trials}\n" if spec.kind == "tune" else "")
    Store.check(out, text, resume)
    store = None
    try:
        with (nullcontext(engine) if engine is not None
              else Engine(workers, scheduler, security, dashboard)) as opened:
            store = Store(out, text, resume)  # once the cluster is reached
            (run_tune if spec.kind == "tune" else run_sweep)(spec, opened, store)
    except KeyboardInterrupt:
        if store is not None:
            write_outputs(spec, store, out, complete=False)
        raise
    finally:
        if store is not None:
            store.close()
    summary = write_outputs(spec, store, out, complete=True)
    best = best_record(spec, store.records) if spec.kind == "tune" else None
    if confirm and best is not None:
        from .confirm import confirm as run_confirmation
        summary["confirmation"] = run_confirmation(spec, best_law(spec, best), best,
                                                   store.records, out, isolate)
        write_json(out / "summary.json", summary)
    return summary


def best_law(spec: Spec, record: dict) -> dict:
    """The controller_node parameters of a tune record."""
    law = trial_law(spec, full_law(spec), record["values"])
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in law.items()}


def write_outputs(spec: Spec, store: Store, out: Path, complete: bool) -> dict:
    records = store.records
    write_trials_csv(spec, records, out)
    if spec.kind == "tune":
        summary = tune_summary(spec, records, spec.trials)
        best = best_record(spec, records)
        logs = {}
        if best is not None and complete:
            write_best_yaml(spec, best_law(spec, best), out / "best.yaml", best)
            condition = spec.conditions[best.get("worst_condition", 0)]
            runs = [("baseline", best_law(spec, records["baseline"])),
                    ("best", best_law(spec, best))]
            runs += [(label, law) for label, law in spec.compare]
            for label, law in runs:
                log = run_case(case_of(spec, law, condition), keep_log=True)["log"]
                if log is not None:  # None: that run failed
                    logs[label] = log
        summary["figures"] = tune_figures(spec, records, out, logs)
    else:
        summary = sweep_summary(spec, records, len(spec.laws) * len(spec.conditions))
        summary["figures"] = sweep_figures(spec, records, out)
    summary["complete"] = complete
    write_json(out / "summary.json", summary)
    return summary
