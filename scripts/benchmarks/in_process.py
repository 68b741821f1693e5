"""The in-process runner's real-time factor (adaptive_control_ros.runner.run_closed_loop, no
ROS) on the TR-robot with the composite law of tr_composite.yaml, the tr_circle reference and
the plant of tr_robot.yaml (the fastest of ``--repeats`` runs, and their median), the same on
arm3 and, with ``--scale``, on every robot of benchlib.SCALE_ROBOTS (the cost at scale, issue 25:
the composite law of each robot's case, each with its breakdown); and where one step's time goes
(law, MuJoCo plant, reference, the runner's logging), each timed alone on the same run.

``--save FILE.npz`` stores the trajectories of every law (adaptive and PID family) on every
robot it applies to (2 s each); ``--compare FILE.npz`` runs them again and reports, per run, the
largest relative difference from the stored ones and which runs differ by more than 1e-12: the
check that a refactor or a speed change leaves the laws' results identical.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchlib import (ROBOT_CASES, SCALE_ROBOTS, closed_loop_case, emit, law_gains, law_values,
                      log, stats_us)

DT = 1e-3


def real_time_factor(duration: float, repeats: int, robot: str = "tr_robot") -> dict:
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    law_type, gains, source = law_gains("composite", robot)
    walls = []
    for _ in range(repeats):
        plant, reference = closed_loop_case(robot)
        law = law_type(RobotModel(robot), gains, DT)
        t0 = time.perf_counter()
        run_closed_loop(plant, law, reference, duration)
        walls.append(time.perf_counter() - t0)
    best, median = min(walls), float(np.median(walls))
    return {"robot": robot, "duration_sim_s": duration, "gains": source, "wall_s": walls,
            "real_time_factor": duration / best, "real_time_factor_median": duration / median,
            "us_per_step": best / duration * DT * 1e6}


class Timed:
    """Wraps a callable, or one method of an object (its other attributes pass through), and
    records the wall time of each call."""

    def __init__(self, target, method: str | None = None):
        self.target, self.method, self.times = target, method, []
        self._call = getattr(target, method) if method else target
        if method:
            setattr(self, method, self._timed)  # only that method: hasattr says what target has

    def __getattr__(self, name):
        return getattr(self.target, name)

    def _timed(self, *args):
        t0 = time.perf_counter()
        out = self._call(*args)
        self.times.append(time.perf_counter() - t0)
        return out

    def __call__(self, *args):
        return self._timed(*args)


def breakdown(duration: float, robot: str = "tr_robot") -> dict:
    """Mean time per step of each part of the runner's loop (each wrapped and timed) on the
    composite case of ``robot``."""
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    law_type, gains, _ = law_gains("composite", robot)
    plant, reference = closed_loop_case(robot)
    law = Timed(law_type(RobotModel(robot), gains, DT), "compute")
    timed_plant = Timed(plant, "step")
    # the runner writes a reference with ``into`` into its rows, calls any other
    timed_reference = Timed(reference, "into") if hasattr(reference, "into") else Timed(reference)
    t0 = time.perf_counter()
    run_closed_loop(timed_plant, law, timed_reference, duration)
    total = (time.perf_counter() - t0) / (duration / DT)
    parts = {"law compute": np.mean(law.times), "plant step (MuJoCo)": np.mean(timed_plant.times),
             "reference": np.mean(timed_reference.times)}
    parts["runner loop (state reads, logging) and timing"] = total - sum(parts.values())
    return {"us_per_step": {k: float(v) * 1e6 for k, v in parts.items()},
            "total_us_per_step": total * 1e6,
            "law_compute": stats_us(law.times[100:])}


def trajectories(duration: float) -> dict[str, np.ndarray]:
    """Every law (adaptive and PID family) on every robot it applies to (package gains, else
    the law's defaults with benchlib.BENCH_GAINS), built as the nodes build them
    (``build_law``, ``build_plant``, ``build_reference``), ``duration`` s each. A law that refuses its
    gains on a robot is left out, named under ``skipped/``."""
    from adaptive_control_ros.build import LAWS, build_law
    from adaptive_control_ros.runner import run_closed_loop
    out = {}
    for robot in ROBOT_CASES:
        for name in LAWS:
            try:
                law = build_law(law_values(name, robot)[0])
            except ValueError as err:
                out[f"skipped/{robot}/{name}"] = np.array(str(err))
                continue
            plant, reference = closed_loop_case(robot)
            run = run_closed_loop(plant, law, reference, duration)
            for field in FIELDS:
                out[f"{robot}/{name}/{field}"] = getattr(run, field)
    return out


FIELDS = ("q", "dq", "effort", "parameter_estimate", "gain")
TOLERANCE = 1e-12


def compare(stored: Path, duration: float) -> dict:
    """Per run (robot/law), the largest difference of any stored field relative to the field's
    largest magnitude (at least 1); runs present on one side only are listed."""
    old = np.load(stored)
    new = trajectories(duration)
    runs = sorted({k.rsplit("/", 1)[0] for k in new if not k.startswith("skipped/")})
    worst, missing = {}, sorted(set(old.files) ^ set(new))
    for run in runs:
        diffs = []
        for field in FIELDS:
            key = f"{run}/{field}"
            if key not in old.files:
                continue
            ref, value = old[key], new[key]
            if ref.shape != value.shape:
                diffs.append(np.inf)
                continue
            scale = max(1.0, float(np.abs(ref).max())) if ref.size else 1.0
            diffs.append(float(np.abs(value - ref).max() / scale) if ref.size else 0.0)
        worst[run] = max(diffs, default=np.inf)
    differing = {run: d for run, d in worst.items() if d > TOLERANCE}
    return {"reference": str(stored), "runs": len(runs),
            "largest_relative_difference": max(worst.values()),
            "worst_run": max(worst, key=worst.get), "beyond_1e-12": differing,
            "only_on_one_side": missing, "per_run": worst}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=6.0, help="sim seconds of the RTF run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--save", type=Path, help="store the trajectories of every law on every robot")
    parser.add_argument("--compare", type=Path, help="compare with stored trajectories")
    parser.add_argument("--check-duration", type=float, default=2.0)
    parser.add_argument("--scale", action="store_true",
                        help="only the real-time factor of the composite law on each robot of "
                             f"{', '.join(SCALE_ROBOTS)}")
    args = parser.parse_args()
    if args.scale:
        rows = []
        for robot in SCALE_ROBOTS:
            rows.append(real_time_factor(args.duration, args.repeats, robot))
            rows[-1]["breakdown"] = breakdown(min(args.duration, 2.0), robot)
            log(f"  in-process {robot} composite: {rows[-1]['real_time_factor']:.2f}x real time, "
                f"{rows[-1]['us_per_step']:.0f} us per step")
        emit({"rtf": rows})
        return
    if args.save:
        np.savez(args.save, **trajectories(args.check_duration))
        log(f"trajectories stored in {args.save}")
        emit({"saved": str(args.save)})
        return
    result = {}
    if args.compare:
        result["equality"] = compare(args.compare, args.check_duration)
        eq = result["equality"]
        log(f"  {eq['runs']} runs, largest relative difference "
            f"{eq['largest_relative_difference']:.3g} ({eq['worst_run']})")
        for run, diff in eq["beyond_1e-12"].items():
            log(f"  beyond 1e-12: {run} {diff:.3g}")
        if eq["only_on_one_side"]:
            log(f"  only on one side: {', '.join(eq['only_on_one_side'])}")
    log(f"in-process TR composite: {args.duration} s sim x {args.repeats}")
    result["rtf"] = real_time_factor(args.duration, args.repeats)
    result["rtf_arm3"] = real_time_factor(args.duration, args.repeats, "arm3")  # issue 14: >= 15x
    result["breakdown"] = breakdown(min(args.duration, 3.0))
    log(f"  {result['rtf']['real_time_factor']:.2f}x real time, "
        f"{result['rtf']['us_per_step']:.0f} us per step; arm3 composite "
        f"{result['rtf_arm3']['real_time_factor']:.2f}x")
    emit(result)


if __name__ == "__main__":
    main()
