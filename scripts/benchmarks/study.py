"""Study throughput on the embedded Dask cluster (adaptive_control_ros.studies): the same robust
tune of ``--trials`` trials, each at ``--conditions`` conditions (TR-robot composite,
tr_robot.yaml, tr_circle, tr_composite.yaml with kd in [99, 101], ``--duration`` s per case;
the conditions differ only in the noise seed, which the plant does not use without noise, so
every case costs the same), with 1 worker, 2 workers (and more with ``--workers``),
``--repeats`` times in one run, interleaved (1, 2 / 2, 1 / ...) so that all see the same machine.

A robust trial of K conditions on W workers should take about K/W case times: its K cases
spread over the workers (``plan.run_jobs``). Each run opens its own cluster; start-up (the
workers import the trial's modules) and one short case pinned to each worker are excluded.
Per run:
- trials per minute (a trial = its K cases); a case's wall and CPU time (wall above CPU: the
  worker waited for a core); ``k_over_w``: the wall per trial over K x (the case's wall) / W;
- scheduling and result overhead per trial: (wall x workers - sum of the cases' own wall
  times) / trials, also as a share of a trial's work (the sum of its cases' walls); with 2
  workers it also counts the tail, one worker idle while the other finishes the last case;
- the engine's CPU per trial: the CPU time of this process (scheduler, nannies, client, Optuna,
  the tune's bookkeeping) and of the workers outside their cases, over the trials;
- the machine while it ran (/proc/stat, not namespaced): busy cores, of which this
  benchmark's processes, and the host's load average.

``cpu_bound_speedup``: the speedup the CPU accounting allows on 2 free cores, from the measured
CPU times: with 1 worker one trial per (its cases' CPU + the worker's own engine CPU), with 2
workers two cores over (cases' CPU + all the engine's CPU) per trial. Derived, not measured: the
measured figure is ``speedup_2_over_1``.
The embedded cluster binds 127.0.0.1 only; run inside scripts/ns.sh like the other benchmarks.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import psutil

from benchlib import emit, log, require_namespace


def spec_data(trials: int, conditions: int, duration: float) -> dict:
    return {"name": "bench_study", "plant": {"file": "plant_sim_ros/config/tr_robot.yaml"},
            "reference": {"file": "trajectory_ros/config/tr_circle.yaml"},
            "law": {"file": "adaptive_control_ros/config/tr_composite.yaml"},
            "duration": duration, "metric": {"window": [0.0, duration]},
            "tune": {"trials": trials, "seed": 1, "space": {"kd": {"low": 99.0, "high": 101.0}},
                     "conditions": {"grid": {"seed": list(range(conditions))}}}}


def _jiffies() -> tuple[int, int]:
    """(busy, total) CPU jiffies of the machine."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    total = sum(values[:8])
    return total - values[3] - values[4] - values[7], total


def _cpu_times() -> dict[int, float]:
    """CPU seconds of this process and its children, by pid."""
    out = {}
    me = psutil.Process()
    for proc in [me, *me.children(recursive=True)]:
        try:
            t = proc.cpu_times()
            out[proc.pid] = t.user + t.system
        except psutil.Error:
            pass
    return out


def one_run(workers: int, trials: int, conditions: int, duration: float, work: Path) -> dict:
    from adaptive_control_ros.studies.engine import Engine
    from adaptive_control_ros.studies.plan import case_of
    from adaptive_control_ros.studies.spec import parse_spec
    from adaptive_control_ros.studies.store import Store
    from adaptive_control_ros.studies.trial import run_case
    from adaptive_control_ros.studies.tune import run_tune

    spec = parse_spec(spec_data(trials, conditions, duration))
    short = parse_spec(spec_data(1, 1, 0.05))
    warm = case_of(short, short.law, {})
    with Engine(workers=workers) as engine:
        engine.client.gather([engine.client.submit(run_case, warm, key=f"warm-{a}", pure=False,
                                                   workers=[a])
                              for a in engine.worker_addresses()])
        store = Store(work / f"w{workers}-{time.monotonic_ns()}", "bench", resume=False)
        cpu0, (busy0, total0) = _cpu_times(), _jiffies()
        t0 = time.perf_counter()
        run_tune(spec, engine, store)
        wall = time.perf_counter() - t0
        cpu1, (busy1, total1) = _cpu_times(), _jiffies()
        store.close()
    rows = [r for r in store.records.values() if r.get("kind") == "case"]
    n = len(store.trials())  # the baseline and the trials
    case_walls = [r["wall_s"] for r in rows]
    trial_cpu = sum(r["cpu_s"] for r in rows)
    mean_case = sum(case_walls) / len(rows)
    mean_trial = sum(case_walls) / n
    overhead = (wall * workers - sum(case_walls)) / n
    used = {pid: cpu1[pid] - cpu0[pid] for pid in cpu1 if pid in cpu0}
    client = used.pop(os.getpid())
    workers_cpu = sum(used.values())
    cores = os.cpu_count() or 1
    busy = cores * (busy1 - busy0) / max(1, total1 - total0)
    own = (client + workers_cpu) / wall
    result = {"workers": workers, "trials": n, "conditions": conditions,
              "duration_sim_s": duration, "wall_s": wall, "trials_per_min": 60.0 * n / wall,
              "case_wall_mean_s": mean_case, "wall_per_trial_s": wall / n,
              "k_over_w": (wall / n) / (conditions * mean_case / workers),
              "trial_wall_mean_s": mean_trial, "trial_cpu_mean_s": trial_cpu / n,
              "overhead_per_trial_s": overhead, "overhead_share": overhead / mean_trial,
              "client_cpu_per_trial_s": client / n,
              "worker_cpu_outside_trials_per_trial_s": (workers_cpu - trial_cpu) / n,
              "machine_busy_cores": busy, "benchmark_cores": own, "other_cores": busy - own,
              "loadavg_1min": os.getloadavg()[0],
              "workers_used": len({r["worker"] for r in rows}),
              "statuses": sorted({r["status"] for r in rows})}
    log(f"  {workers} worker(s): {result['trials_per_min']:.1f} trials/min of {conditions} "
        f"conditions, {wall / n:.2f} s per trial = {result['k_over_w']:.3f} x K/W case times "
        f"(case {mean_case:.2f} s wall), trial work {mean_trial:.2f} s wall "
        f"({result['trial_cpu_mean_s']:.2f} s CPU), overhead "
        f"{overhead * 1e3:.0f} ms per trial ({100 * result['overhead_share']:.1f} %), engine CPU "
        f"{1e3 * client / n:.0f} + {1e3 * (workers_cpu - trial_cpu) / n:.0f} ms per trial; "
        f"machine {busy:.2f} cores busy, {result['other_cores']:.2f} by others, load "
        f"{result['loadavg_1min']:.1f}")
    return result


def total(runs: list[dict]) -> dict:
    """One worker count's runs pooled: trials per minute = all trials over all wall time."""
    n = sum(r["trials"] for r in runs)
    wall = sum(r["wall_s"] for r in runs)

    def mean(key: str) -> float:
        return sum(r[key] * r["trials"] for r in runs) / n

    return {"workers": runs[0]["workers"], "trials": n, "duration_sim_s": runs[0]["duration_sim_s"],
            "wall_s": wall, "trials_per_min": 60.0 * n / wall,
            "conditions": runs[0]["conditions"],
            "k_over_w": sum(r["k_over_w"] * r["trials"] for r in runs) / n,
            **{k: mean(k) for k in ("trial_wall_mean_s", "trial_cpu_mean_s", "overhead_per_trial_s",
                                    "case_wall_mean_s", "wall_per_trial_s",
                                    "client_cpu_per_trial_s",
                                    "worker_cpu_outside_trials_per_trial_s")},
            "overhead_share": mean("overhead_per_trial_s") / mean("trial_wall_mean_s"),
            **{k: sum(r[k] * r["wall_s"] for r in runs) / wall
               for k in ("machine_busy_cores", "benchmark_cores", "other_cores")},
            "workers_used": max(r["workers_used"] for r in runs),
            "statuses": sorted({s for r in runs for s in r["statuses"]})}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=6, help="trials per run (and a baseline)")
    parser.add_argument("--conditions", type=int, default=4, help="K: conditions per trial")
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", default="1,2", help="worker counts, 1 and 2 first")
    args = parser.parse_args()
    counts = [int(w) for w in args.workers.split(",")]
    if counts[:2] != [1, 2]:
        parser.error("--workers starts with 1,2 (the speedup compares them)")
    require_namespace()
    repeats = []
    with tempfile.TemporaryDirectory() as work:
        for i in range(args.repeats):
            order = counts if i % 2 == 0 else counts[::-1]
            runs = {k: one_run(k, args.trials, args.conditions, args.duration, Path(work))
                    for k in order}
            runs["speedup_2_over_1"] = runs[2]["trials_per_min"] / runs[1]["trials_per_min"]
            log(f" repeat {i + 1}: 2 workers over 1: {runs['speedup_2_over_1']:.2f}x")
            repeats.append(runs)
    pooled = {k: total([p[k] for p in repeats]) for k in counts}
    one, two = pooled[1], pooled[2]
    rate1 = 1.0 / (one["trial_cpu_mean_s"] + one["worker_cpu_outside_trials_per_trial_s"])
    rate2 = 2.0 / (two["trial_cpu_mean_s"] + two["worker_cpu_outside_trials_per_trial_s"]
                   + two["client_cpu_per_trial_s"])
    emit({"runs": [one, two], "more_workers": [pooled[k] for k in counts[2:]],
          "repeats": [{**{str(k): p[k] for k in counts}, "speedup_2_over_1": p["speedup_2_over_1"]}
                      for p in repeats],
          "speedup_2_over_1": two["trials_per_min"] / one["trials_per_min"],
          "speedups_per_repeat": [p["speedup_2_over_1"] for p in repeats],
          "cpu_bound_speedup": rate2 / rate1,
          "overhead_share_1_worker": one["overhead_share"],
          "machine": {"cpu": _cpu_model(), "cores": os.cpu_count()}})


def _cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


if __name__ == "__main__":
    main()
