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


def _order(trial) -> tuple:
    """baseline, the compared laws, then the trials or points by number."""
    if isinstance(trial, int):
        return (2, trial, "")
    return (0, 0, "") if trial == "baseline" else (1, 0, str(trial))


def ordered(records: dict) -> list[dict]:
    return sorted(records.values(), key=lambda r: _order(r["trial"]))


def value_keys(spec: Spec) -> list[str]:
    return [d.key for d in (spec.space if spec.kind == "tune" else spec.grid + spec.ranges)]


def write_trials_csv(spec: Spec, records: dict, path: Path) -> None:
    keys = value_keys(spec)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["trial", "law", *keys, *COLUMNS_AFTER])
        for r in ordered(records):
            w.writerow([r["trial"], r.get("law", ""), *[r["values"].get(k) for k in keys],
                        *[r.get(c) for c in COLUMNS_AFTER]])


def status_counts(records: dict) -> dict:
    out: dict = {}
    for r in records.values():
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out


def best_record(records: dict) -> Optional[dict]:
    ok = [r for r in records.values() if r["status"] == "ok" and isinstance(r["trial"], int)]
    return min(ok, key=lambda r: r["objective"]) if ok else None


def _metrics(r: Optional[dict]) -> Optional[dict]:
    if r is None:
        return None
    return {"trial": r["trial"], "values": r["values"], "objective": r.get("objective"),
            "status": r["status"], "reason": r.get("reason", ""),
            **{m: r.get(m) for m in METRICS}}


def tune_summary(spec: Spec, records: dict, expected: int) -> dict:
    baseline, best = records.get("baseline"), best_record(records)
    summary = {"name": spec.name, "kind": "tune", "trials_expected": expected,
               "trials_recorded": sum(isinstance(r["trial"], int) for r in records.values()),
               "status": status_counts(records), "window": list(spec.metric.window),
               "weights": spec.metric.weights, "baseline": _metrics(baseline),
               "best": _metrics(best),
               "compare": {r["law"]: _metrics(r) for r in ordered(records)
                           if str(r["trial"]).startswith("compare:")}}
    if baseline and best and baseline.get("objective"):
        summary["best_over_baseline"] = best["objective"] / baseline["objective"]
    return summary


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
    header = (f"# best of study {spec.name}: trial {record['trial']}, objective "
              f"{record['objective']:.9g} ({', '.join(f'{k} = {v:.6g}' for k, v in record['values'].items())})\n")
    body = {"controller": {"ros__parameters": {k: (list(v) if isinstance(v, tuple) else v)
                                               for k, v in law.items()}}}
    path.write_text(header + yaml.safe_dump(body, sort_keys=False))


def tune_figures(spec: Spec, records: dict, out: Path, logs: dict) -> list[str]:
    """objective.png (objective per trial, best so far, baseline), best_vs_baseline.png
    (|e(t)| of the baseline and the best gains, in-process)."""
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
    return names


def sweep_figures(spec: Spec, records: dict, out: Path) -> list[str]:
    """One figure per grid key (each metric against it, per law: the mean over the other keys
    and every point), and with random samples a box plot per metric and law."""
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
    if spec.ranges:
        fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 3.6))
        labels = [label for label, _ in spec.laws]
        for ax, m in zip(axes, METRICS):
            ax.boxplot([[r[m] for r in rows if r["law"] == label] or [np.nan] for label in labels],
                       tick_labels=labels)
            ax.set_title(f"{m} over the random samples")
        fig.tight_layout()
        fig.savefig(out / "sweep_random.png", dpi=100)
        plt.close(fig)
        names.append("sweep_random.png")
    return names


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=1, default=float))
