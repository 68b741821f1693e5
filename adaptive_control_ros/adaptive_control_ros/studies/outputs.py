"""A study's outputs in DIR: trials.csv, summary.json, figures and (tune) best.yaml.

trials.csv: one row per trial or point (baseline first): its values, metrics, objective,
status, refusal or failure reason, wall and CPU time and the address of the worker that ran it.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from .spec import METRICS, Spec  # noqa: E402

COLUMNS_AFTER = [*METRICS, "objective", "status", "reason", "wall_s", "cpu_s", "worker"]
NO_BETTER = "no trial beat the baseline: best.yaml holds the baseline's gains"


def _order(trial) -> tuple:
    """baseline, the compared laws, then the trials or points by number."""
    if isinstance(trial, int):
        return (2, trial, "")
    return (0, 0, "") if trial == "baseline" else (1, 0, str(trial))


def ordered(records: dict) -> list[dict]:
    """Trial (or point) records, cases left out, baseline and compared laws first."""
    return sorted((r for r in records.values() if r.get("kind") != "case"),
                  key=lambda r: (_order(r["trial"]), r.get("condition", 0)))


def value_keys(spec: Spec) -> list[str]:
    return [d.key for d in (spec.space if spec.kind == "tune" else spec.grid + spec.ranges)]


def write_trials_csv(spec: Spec, records: dict, out: Path) -> None:
    """trials.csv (trials or points); a robust tune's cases.csv (one row per trial and
    condition: the condition's values, the case's metrics)."""
    keys = value_keys(spec)
    extra = ["worst_condition"] if spec.kind == "tune" and spec.robust else []
    _csv(out / "trials.csv", ["trial", "law", *keys, *COLUMNS_AFTER, *extra],
         [[r["trial"], r.get("law", ""), *[r["values"].get(k) for k in keys],
           *[r.get(c) for c in COLUMNS_AFTER + extra]] for r in ordered(records)])
    if extra:
        dims = list(spec.dimensions)
        cases = sorted((r for r in records.values() if r.get("kind") == "case"),
                       key=lambda r: (_order(r["trial"]), r["condition"]))
        _csv(out / "cases.csv", ["trial", "law", "condition", *dims, *COLUMNS_AFTER],
             [[r["trial"], r.get("law", ""), r["condition"], *[r["values"].get(k) for k in dims],
               *[r.get(c) for c in COLUMNS_AFTER]] for r in cases])


def _csv(path: Path, header: list, rows: list) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def status_counts(records: dict) -> dict:
    out: dict = {}
    for r in ordered(records):
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out


def candidates(records: dict) -> list[dict]:
    """The records best.yaml may take: the baseline (first: a tie keeps it) and the trials that
    ran ok."""
    return [r for r in ordered(records) if r["status"] == "ok"
            and (r["trial"] == "baseline" or isinstance(r["trial"], int))]


def pareto_front(records: dict) -> list[dict]:
    """The candidates no other dominates (<= in every objective, < in one)."""
    rows = candidates(records)

    def dominates(a, b) -> bool:
        return (all(x <= y for x, y in zip(a["objectives"], b["objectives"]))
                and any(x < y for x, y in zip(a["objectives"], b["objectives"])))

    return [r for r in rows if not any(dominates(o, r) for o in rows)]


def best_record(spec: Spec, records: dict) -> Optional[dict]:
    """The least objective of the candidates; with several objectives the spec's pick on the
    Pareto front: those within ``within`` of the front's best of each name, then the least
    ``least``."""
    rows = candidates(records)
    if not rows:
        return None
    names = list(spec.objectives.names)
    if len(names) == 1:
        return min(rows, key=lambda r: r["objectives"][0])
    front = pareto_front(records)
    for name, fraction in spec.objectives.within:
        i = names.index(name)
        best = min(r["objectives"][i] for r in front)
        front = [r for r in front if r["objectives"][i] <= (1.0 + fraction) * best]
    i = names.index(spec.objectives.least)
    return min(front, key=lambda r: r["objectives"][i])


def _metrics(spec: Spec, r: Optional[dict]) -> Optional[dict]:
    if r is None:
        return None
    out = {"trial": r["trial"], "values": r["values"], "objective": r.get("objective"),
           "status": r["status"], "reason": r.get("reason", ""),
           **{m: r.get(m) for m in METRICS}}
    if r.get("objectives") is not None and len(spec.objectives.names) > 1:
        out["objectives"] = dict(zip(spec.objectives.names, r["objectives"]))
    if spec.robust and r.get("worst_condition") is not None:
        out["worst_condition"] = {"index": r["worst_condition"],
                                  "values": spec.conditions[r["worst_condition"]]}
    return out


def tune_summary(spec: Spec, records: dict, expected: int) -> dict:
    baseline, best = records.get("baseline"), best_record(spec, records)
    trials = [r for r in candidates(records) if isinstance(r["trial"], int)]
    summary = {"name": spec.name, "kind": "tune", "trials_expected": expected,
               "trials_recorded": sum(isinstance(r["trial"], int) for r in ordered(records)),
               "status": status_counts(records), "window": list(spec.metric.window),
               "weights": spec.metric.weights, "objectives": list(spec.objectives.names),
               "baseline": _metrics(spec, baseline), "best": _metrics(spec, best),
               "compare": {r["law"]: _metrics(spec, r) for r in ordered(records)
                           if str(r["trial"]).startswith("compare:")}}
    if best is not None:
        summary["beat_baseline"] = best["trial"] != "baseline"
        if not summary["beat_baseline"]:
            summary["note"] = NO_BETTER
            summary["best_trial"] = _metrics(spec, min(trials, key=lambda r: r["objectives"][0])
                                             if trials else None)
    if baseline and best and baseline.get("objective"):
        summary["best_over_baseline"] = best["objective"] / baseline["objective"]
    if spec.robust:
        summary["conditions"] = spec.conditions
        summary["reduce"] = spec.objectives.reduce
        summary["at_conditions"] = {
            label: [c.get("objective") for c in cases_of(records, r["trial"])]
            for label, r in [("baseline", baseline), ("best", best),
                             *[(r["law"], r) for r in ordered(records)
                               if str(r["trial"]).startswith("compare:")]] if r is not None}
    if len(spec.objectives.names) > 1:
        summary["pareto_front"] = [_metrics(spec, r) for r in pareto_front(records)]
        summary["choose"] = {"least": spec.objectives.least,
                             "within": dict(spec.objectives.within)}
    return summary


def cases_of(records: dict, trial) -> list[dict]:
    return sorted((r for r in records.values()
                   if r.get("kind") == "case" and str(r["trial"]) == str(trial)),
                  key=lambda r: r["condition"])


def sweep_summary(spec: Spec, records: dict, expected: int) -> dict:
    """Per law and grid key: each value's metrics, the mean and max over the other keys."""
    laws: dict = {}
    for label, _ in spec.laws:
        rows = [r for r in records.values() if r["law"] == label]
        per_key = {}
        for d in spec.grid:
            entries = []
            for v in d.values:
                at = [r for r in rows if r["values"].get(d.key) == v]
                ok = [r for r in at if r["status"] == "ok"]
                entry = {"value": v, "points": len(at), "failed": len(at) - len(ok)}
                for m in METRICS:
                    vals = [r[m] for r in ok]
                    entry[f"{m}_mean"] = float(np.mean(vals)) if vals else None
                    entry[f"{m}_max"] = float(np.max(vals)) if vals else None
                entries.append(entry)
            per_key[d.key] = entries
        laws[label] = {"status": status_counts({r["trial"]: r for r in rows}), "by": per_key}
    return {"name": spec.name, "kind": "sweep", "points_expected": expected,
            "points_recorded": len(records), "status": status_counts(records),
            "window": list(spec.metric.window), "laws": laws}


def write_best_yaml(spec: Spec, law: dict, path: Path, record: dict) -> None:
    """A controller_node --params-file of the best gains."""
    what = (f"trial {record['trial']}" if record["trial"] != "baseline"
            else f"the baseline ({NO_BETTER.split(':')[0]})")
    header = (f"# best of study {spec.name}: {what}, objective {record['objective']:.9g} "
              f"({', '.join(f'{k} = {v:.6g}' for k, v in record['values'].items())})\n")
    body = {"controller": {"ros__parameters": {k: (list(v) if isinstance(v, tuple) else v)
                                               for k, v in law.items()}}}
    path.write_text(header + yaml.safe_dump(body, sort_keys=False))


def tune_figures(spec: Spec, records: dict, out: Path, logs: dict) -> list[str]:
    """objective.png (objective per trial, best so far, baseline), best_vs_baseline.png
    (|e(t)| of the baseline, the best gains and the compared laws, in-process, at the nominal
    case or a robust tune's worst condition of the best), conditions.png (a robust tune: the
    objective of each at every condition), pareto.png (two or more objectives: the first two
    of every trial, the front and the pick)."""
    rows = [r for r in ordered(records) if isinstance(r["trial"], int)]
    fig, ax = plt.subplots(figsize=(7, 4))
    ok = [(int(r["trial"]), r["objective"]) for r in rows if r["status"] == "ok"]
    if ok:
        n, v = np.array(ok).T
        ax.semilogy(n, v, ".", label="trial")
        ax.semilogy(n, np.minimum.accumulate(v), "-", label="best so far")
    bad = [int(r["trial"]) for r in rows if r["status"] != "ok"]
    if bad and ok:
        ax.plot(bad, np.full(len(bad), np.max(v)), "x", color="red", label="refused or failed")
    base = records.get("baseline")
    if base and base.get("objective") is not None:
        ax.axhline(base["objective"], color="k", ls="--", label="baseline (spec gains)")
    for r in ordered(records):
        if str(r["trial"]).startswith("compare:") and r.get("objective") is not None:
            ax.axhline(r["objective"], ls=":", color="C3", label=r["law"])
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.set_title(spec.name)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "objective.png", dpi=110)
    plt.close(fig)
    names = ["objective.png"]
    if logs:
        fig, ax = plt.subplots(figsize=(7, 4))
        for label, log in logs.items():
            ax.semilogy(log.t, np.linalg.norm(log.position_error, axis=1) + 1e-12, label=label)
        ax.axvspan(*spec.metric.window, color="0.9", zorder=0, label="metric window")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|e| (m, rad)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "best_vs_baseline.png", dpi=110)
        plt.close(fig)
        names.append("best_vs_baseline.png")
    best = best_record(spec, records)
    if spec.robust and best is not None:
        names.append(_conditions_figure(spec, records, best, out))
    if len(spec.objectives.names) > 1 and best is not None:
        names.append(_pareto_figure(spec, records, best, out))
    return names


def _conditions_figure(spec: Spec, records: dict, best: dict, out: Path) -> str:
    fig, ax = plt.subplots(figsize=(max(6, 0.5 * len(spec.conditions) + 3), 4))
    runs = [("baseline", records.get("baseline")), (f"best (trial {best['trial']})", best)]
    runs += [(r["law"], r) for r in ordered(records) if str(r["trial"]).startswith("compare:")]
    x = np.arange(len(spec.conditions))
    failed = []
    for label, r in runs:
        cases = cases_of(records, r["trial"]) if r else []
        if len(cases) == len(x):
            line, = ax.semilogy(x, [c["objective"] if c.get("objective") is not None else np.nan
                                    for c in cases], "-o", ms=3, label=label)
            failed += [(c["condition"], line.get_color()) for c in cases if c["status"] != "ok"]
    for i, (condition, color) in enumerate(failed):  # at the top, the colour of its run
        ax.plot(condition, ax.get_ylim()[1], "x", ms=9, mew=2, color=color, clip_on=False,
                label="failed (diverged)" if i == 0 else None)
    ax.set_xticks(x, [", ".join(f"{v:g}" for v in c.values()) for c in spec.conditions],
                  rotation=60, fontsize=7)
    ax.set_xlabel(", ".join(spec.dimensions))
    ax.set_ylabel("objective")
    ax.set_title(f"{spec.name}: at each condition")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "conditions.png", dpi=110)
    plt.close(fig)
    return "conditions.png"


def _pareto_figure(spec: Spec, records: dict, best: dict, out: Path) -> str:
    names = spec.objectives.names
    rows = candidates(records)
    front = pareto_front(records)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot([r["objectives"][0] for r in rows], [r["objectives"][1] for r in rows], ".",
            color="0.6", label="trial")
    front = sorted(front, key=lambda r: r["objectives"][0])
    ax.plot([r["objectives"][0] for r in front], [r["objectives"][1] for r in front], "-o",
            ms=4, label="Pareto front")
    base = records.get("baseline")
    if base and base.get("objectives"):
        ax.plot(*base["objectives"][:2], "ks", label="baseline")
    ax.plot(*best["objectives"][:2], "r*", ms=12, label=f"chosen (trial {best['trial']})")
    ax.set_xscale("log")
    ax.set_xlabel(f"{names[0]} ({spec.objectives.reduce})")
    ax.set_ylabel(f"{names[1]} ({spec.objectives.reduce})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "pareto.png", dpi=110)
    plt.close(fig)
    return "pareto.png"


def sweep_figures(spec: Spec, records: dict, out: Path) -> list[str]:
    """One figure per grid key (each metric against it, per law: the mean over the other keys
    and every point), one per sampled key (every point against its sampled value)."""
    names = []
    rows = [r for r in records.values() if r["status"] == "ok"]
    for d in spec.grid:
        fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 3.6))
        for ax, m in zip(axes, METRICS):
            for label, _ in spec.laws:
                pts = [(r["values"][d.key], r[m]) for r in rows if r["law"] == label]
                if not pts:
                    continue
                x, y = np.array(pts, dtype=float).T
                xs = np.unique(x)
                line, = ax.plot(xs, [y[x == v].mean() for v in xs], "-o", ms=3, label=label)
                ax.plot(x, y, ".", color=line.get_color(), alpha=0.4)
            ax.set_xlabel(d.key)
            ax.set_title(m)
            if m != "settling_time":
                ax.set_yscale("log")
        axes[0].legend()
        fig.tight_layout()
        name = f"sweep_{d.key.replace('[', '_').replace(']', '')}.png"
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
        names.append(name)
    for d in spec.ranges:  # each metric against the sampled value, per law
        fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 3.6))
        for ax, m in zip(axes, METRICS):
            for label, _ in spec.laws:
                pts = [(r["values"][d.key], r[m]) for r in rows if r["law"] == label]
                if pts:
                    ax.plot(*np.array(pts, dtype=float).T, "o", ms=3, label=label)
            ax.set_xlabel(f"{d.key} (sampled)")
            ax.set_title(m)
        axes[0].legend()
        fig.tight_layout()
        name = f"sweep_{d.key.replace('[', '_').replace(']', '')}.png"
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
        names.append(name)
    return names


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=1, default=float))
