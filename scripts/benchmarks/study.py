"""Study throughput on the embedded Dask cluster (adaptive_control_ros.studies): the same sweep
of ``--trials`` TR-robot composite trials (tr_robot.yaml, tr_circle, tr_composite.yaml,
``--duration`` s each; the points differ only in the noise seed, which the plant does not use
without noise) with 1 worker, then with 2 workers, in one run.

Per run: trials per minute over the sweep (cluster start-up and one warm-up trial per worker
excluded), a trial's wall and CPU time (wall above CPU: the worker waited for a core), and the scheduling and result overhead per trial with 1 worker:
(sweep wall - sum of the trials' own wall times) / trials, also as a share of a trial's wall.
The embedded cluster binds 127.0.0.1 only; run inside scripts/ns.sh like the other benchmarks.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from benchlib import emit, log, require_namespace


def spec_data(trials: int, duration: float) -> dict:
    return {"name": "bench_study", "plant": {"file": "plant_sim_ros/config/tr_robot.yaml"},
            "reference": {"file": "trajectory_ros/config/tr_circle.yaml"},
            "duration": duration, "metric": {"window": [0.0, duration]},
            "sweep": {"laws": [{"name": "composite",
                                "file": "adaptive_control_ros/config/tr_composite.yaml"}],
                      "grid": {"seed": list(range(trials))}}}


def one_run(workers: int, trials: int, duration: float, work: Path) -> dict:
    from adaptive_control_ros.studies.engine import Engine
    from adaptive_control_ros.studies.spec import parse_spec
    from adaptive_control_ros.studies.store import Store
    from adaptive_control_ros.studies.sweep import point_case, run_sweep, sweep_points
    from adaptive_control_ros.studies.trial import run_case

    spec = parse_spec(spec_data(trials, duration))
    warm = point_case(parse_spec(spec_data(1, 0.05)), sweep_points(parse_spec(spec_data(1, 0.05)))[0])
    with Engine(workers=workers) as engine:
        engine.client.gather([engine.submit(run_case, warm, key=f"warm-{i}")
                              for i in range(workers)])
        store = Store(work / f"w{workers}", "bench", resume=False)
        t0 = time.perf_counter()
        run_sweep(spec, engine, store)
        wall = time.perf_counter() - t0
        store.close()
    rows = list(store.records.values())
    trial_walls = [r["wall_s"] for r in rows]
    mean_trial = sum(trial_walls) / len(trial_walls)
    overhead = (wall * workers - sum(trial_walls)) / len(rows)
    result = {"workers": workers, "trials": len(rows), "duration_sim_s": duration,
              "wall_s": wall, "trials_per_min": 60.0 * len(rows) / wall,
              "trial_wall_mean_s": mean_trial,
              "trial_cpu_mean_s": sum(r["cpu_s"] for r in rows) / len(rows),
              "overhead_per_trial_s": overhead, "overhead_share": overhead / mean_trial,
              "workers_used": len({r["worker"] for r in rows}),
              "statuses": sorted({r["status"] for r in rows})}
    log(f"  {workers} worker(s): {result['trials_per_min']:.1f} trials/min, trial "
        f"{mean_trial:.2f} s wall ({result['trial_cpu_mean_s']:.2f} s CPU), overhead {overhead * 1e3:.0f} ms per trial "
        f"({100 * result['overhead_share']:.1f} %)")
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--duration", type=float, default=6.0)
    args = parser.parse_args()
    require_namespace()
    with tempfile.TemporaryDirectory() as work:
        runs = [one_run(n, args.trials, args.duration, Path(work)) for n in (1, 2)]
    one, two = runs
    emit({"runs": runs, "speedup_2_over_1": two["trials_per_min"] / one["trials_per_min"],
          "overhead_share_1_worker": one["overhead_share"]})


if __name__ == "__main__":
    main()
