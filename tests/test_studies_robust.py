"""Robust and multi-objective tunes, law gains as conditions, the baseline as a candidate
(adaptive_control_ros.studies): spec checks, the reductions, tiny tunes on an embedded Dask
cluster of two workers, and a robust study killed (SIGKILL) and resumed.

Cases are short (0.3-0.5 s of sim time on the TR-robot); every wait is on a condition.
"""
from __future__ import annotations

import copy
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from adaptive_control_ros.studies import SpecError, load_spec, run_study
from adaptive_control_ros.studies.engine import Engine
from adaptive_control_ros.studies.plan import case_of, reduce_values, reduced
from adaptive_control_ros.studies.spec import parse_spec
from adaptive_control_ros.studies.sweep import point_case, sweep_points

PLANT = {"file": "plant_sim_ros/config/tr_robot.yaml", "set": {"joint_damping": [0.0, 0.0]}}
REFERENCE = {"file": "trajectory_ros/config/tr_circle.yaml"}
COMPOSITE = "adaptive_control_ros/config/tr_composite.yaml"


def robust_spec(trials: int = 4, duration: float = 0.4, **tune) -> dict:
    """Composite, kd tuned, at b on phi = 0 and 20 N m s/rad (the worst of the two)."""
    return copy.deepcopy({
        "name": "tiny_robust", "plant": PLANT, "reference": REFERENCE,
        "law": {"file": COMPOSITE}, "duration": duration,
        "metric": {"window": [0.1, duration]},
        "tune": {"trials": trials, "seed": 2,
                 "space": {"kd": {"low": 50.0, "high": 800.0, "log": True}},
                 "conditions": {"grid": {"joint_damping[1]": [0.0, 20.0]}}, **tune}})


def write(tmp_path: Path, name: str, spec: dict) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def lines(out: Path) -> list[dict]:
    """trials.jsonl's records; a last line cut by a kill is left out."""
    text = (out / "trials.jsonl").read_text()
    return [json.loads(line) for line in text[: text.rfind("\n") + 1].splitlines() if line]


@pytest.fixture(scope="module")
def engine():
    with Engine(workers=2) as opened:
        yield opened


# -- spec -----------------------------------------------------------------------------------
@pytest.mark.parametrize("change, named", [
    (lambda t: t["conditions"]["grid"].update(kdd=[1.0]), "kdd is no plant_node parameter"),
    (lambda t: t["conditions"]["grid"].update(control_period=[0.001]),
     "write plant.control_period"),
    (lambda t: t.update(reduce={"quantile": 1.5}), "tune.reduce.quantile"),
    (lambda t: t.update(reduce="median"), "tune.reduce"),
    (lambda t: t.update(objectives=["rms_position_error", "rms_effort"]), "tune.choose"),
    (lambda t: t.update(objectives=["rms_eror"]), "unknown metric 'rms_eror'"),
    (lambda t: t.update(objectives=["rms_position_error", "rms_effort"],
                        choose={"least": "settling_time"}), "tune.choose.least"),
    (lambda t: t.update(sampler="cmaes"), "tune.sampler"),
])
def test_robust_spec_errors_name_the_key(change, named):
    spec = robust_spec()
    change(spec["tune"])
    with pytest.raises(SpecError, match=named.replace("[", r"\[").replace(".", r"\.")):
        parse_spec(spec)


def test_conditions_resolved_once_on_the_right_node():
    """A grid of a plant parameter times a law gain (kd, one for every joint) and an indexed
    gain (a0[2], the model's initial payload estimate): 2 x 2 x 2 conditions, each case with
    the values set on its node."""
    spec = robust_spec()
    spec["tune"]["conditions"] = {"grid": {"joint_damping[1]": [0.0, 20.0], "lam": [5.0, 50.0],
                                           "a0[2]": [1.0, 3.0]}}
    parsed = parse_spec(spec)
    assert [d.node for d in parsed.grid] == ["plant", "law", "law"]
    assert len(parsed.conditions) == 8 and parsed.conditions[0] == {
        "joint_damping[1]": 0.0, "lam": 5.0, "a0[2]": 1.0}
    case = case_of(parsed, parsed.law, parsed.conditions[7])
    assert case.plant["joint_damping"] == [0.0, 20.0]
    assert case.law["lam"] == [50.0, 50.0] and case.law["a0"] == [3.0, 2.0, 3.0]
    assert parsed.law["lam"] == [10.0, 10.0]  # the spec's own law untouched
    spec["plant"]["set"]["joint_friction"] = [0.0, 0.0]  # an element varies: the array given
    spec["tune"]["conditions"] = {"random": {"samples": 3, "seed": 4, "ranges": {
        "k1": {"low": 1.0, "high": 20.0, "log": True},
        "joint_friction[1]": {"low": 0.0, "high": 2.0}}}}
    drawn = parse_spec(spec)
    assert [d.node for d in drawn.ranges] == ["law", "plant"] and len(drawn.conditions) == 3
    case = case_of(drawn, drawn.law, drawn.conditions[2])
    assert case.law["k1"] == drawn.conditions[2]["k1"] and 1.0 <= case.law["k1"] <= 20.0
    assert case.plant["joint_friction"][1] == drawn.conditions[2]["joint_friction[1]"]


def test_reductions():
    values = [1.0, 4.0, 2.0, 3.0]
    assert reduce_values(values, "worst") == 4.0
    assert reduce_values(values, "mean") == 2.5
    assert reduce_values(values, 0.5) == 2.5 and reduce_values(values, 0.9) == pytest.approx(3.7)
    spec = parse_spec(robust_spec(reduce={"quantile": 0.5}))
    ok = [{"status": "ok", "reason": "", "condition": i, "values": c, "worker": "w",
           "wall_s": 1.0, "cpu_s": 0.5, "objective": o,
           **{m: o for m in ("rms_position_error", "max_position_error", "rms_effort",
                             "rms_effort_rate", "settling_time")}}
          for i, (c, o) in enumerate(zip(spec.conditions, [2.0, 6.0]))]
    record = reduced(spec, ok)
    assert record["objective"] == 4.0 and record["objectives"] == [4.0]
    assert record["worst_condition"] == 1 and record["wall_s"] == 2.0
    failed = reduced(spec, [ok[0], {**ok[1], "status": "failed", "reason": "diverged"}])
    assert failed["status"] == "failed" and "diverged (condition 1" in failed["reason"]


# -- sweeps over a law gain ----------------------------------------------------------------
@pytest.mark.processes
def test_sweep_over_a_law_gain(tmp_path, engine):
    """grid: {kd: [...]} (once refused as "plant_node has no parameter kd"): each point runs
    with kd on every joint, and a larger kd tracks better; a figure against kd."""
    spec = {"name": "kd_sweep", "plant": PLANT, "reference": REFERENCE, "duration": 0.4,
            "metric": {"window": [0.1, 0.4]},
            "sweep": {"laws": [{"name": "composite", "file": COMPOSITE}],
                      "grid": {"kd": [20.0, 400.0]}}}
    parsed = load_spec(write(tmp_path, "kd", spec))
    assert [point_case(parsed, p).law["kd"] for p in sweep_points(parsed)] == [[20.0] * 2,
                                                                               [400.0] * 2]
    summary = run_study(parsed, tmp_path / "out", engine=engine)
    rows = sorted(lines(tmp_path / "out"), key=lambda r: r["values"]["kd"])
    assert summary["status"] == {"ok": 2}
    assert rows[1]["rms_position_error"] < 0.5 * rows[0]["rms_position_error"], rows
    assert "sweep_kd.png" in summary["figures"] and (tmp_path / "out" / "sweep_kd.png").is_file()


# -- tunes ---------------------------------------------------------------------------------
@pytest.mark.processes
def test_robust_tune_records_every_case_and_reduces_the_worst(tmp_path, engine):
    out = tmp_path / "out"
    summary = run_study(load_spec(write(tmp_path, "robust", robust_spec())), out, engine=engine,
                        confirm=False)
    rows = lines(out)
    cases = [r for r in rows if r.get("kind") == "case"]
    trials = {r["trial"]: r for r in rows if r.get("kind") != "case"}
    assert sorted(trials, key=str) == sorted(["baseline", 0, 1, 2, 3], key=str)
    assert sorted((str(c["trial"]), c["condition"]) for c in cases) == sorted(
        (str(t), i) for t in trials for i in (0, 1))  # every trial at every condition, once
    assert {c["worker"] for c in cases} == set(engine.worker_addresses())
    for t, record in trials.items():
        mine = sorted((c for c in cases if c["trial"] == t), key=lambda c: c["condition"])
        assert [c["values"] for c in mine] == [{"joint_damping[1]": 0.0},
                                               {"joint_damping[1]": 20.0}]
        assert record["objective"] == max(c["objective"] for c in mine)
        assert record["worst_condition"] == int(np.argmax([c["objective"] for c in mine]))
        if t == "baseline":
            assert summary["at_conditions"]["baseline"] == [c["objective"] for c in mine]
    # b = 20 costs every gain more error than b = 0
    assert all(r["worst_condition"] == 1 for r in trials.values())
    best = min(trials.values(), key=lambda r: r["objective"])
    assert summary["best"]["trial"] == best["trial"]
    csv_rows = (out / "cases.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + len(cases) and "joint_damping[1]" in csv_rows[0]
    assert "conditions.png" in summary["figures"]


@pytest.mark.processes
def test_baseline_kept_when_no_trial_beats_it(tmp_path, engine):
    """Trials confined to kd in [10, 12] cannot beat the baseline's kd = 400: best.yaml holds
    the baseline's gains and the summary says that no trial beat it."""
    spec = robust_spec(trials=3, space={"kd": {"low": 10.0, "high": 12.0}})
    spec["law"]["set"] = {"kd": [400.0, 400.0]}
    spec["tune"].pop("conditions")
    out = tmp_path / "out"
    summary = run_study(load_spec(write(tmp_path, "base", spec)), out, engine=engine, confirm=False)
    assert summary["beat_baseline"] is False and "no trial beat the baseline" in summary["note"]
    assert summary["best"]["trial"] == "baseline"
    assert summary["best_trial"]["objective"] > summary["baseline"]["objective"]
    best = yaml.safe_load((out / "best.yaml").read_text())["controller"]["ros__parameters"]
    assert best["kd"] == [400.0, 400.0]
    assert "the baseline" in (out / "best.yaml").read_text().splitlines()[0]


@pytest.mark.processes
def test_multi_objective_front_and_pick(tmp_path, engine):
    """RMS error against RMS effort rate (both the worst over the two conditions): the front is
    Optuna's best_trials (plus the baseline where nothing dominates it), the pick the least
    effort rate within 10 % of the front's least error."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    spec = robust_spec(trials=6, objectives=["rms_position_error", "rms_effort_rate"],
                       choose={"least": "rms_effort_rate", "within": {"rms_position_error": 0.1}})
    out = tmp_path / "out"
    summary = run_study(load_spec(write(tmp_path, "multi", spec)), out, engine=engine,
                        confirm=False)
    trials = [r for r in lines(out) if r.get("kind") != "case" and r["status"] == "ok"]
    study = optuna.load_study(study_name="tiny_robust", storage=JournalStorage(
        JournalFileBackend(str(out / "optuna.journal"))))
    front = {r["trial"] for r in summary["pareto_front"]}
    assert front - {"baseline"} == {t.number for t in study.best_trials}
    points = {r["trial"]: r["objectives"] for r in trials}
    for t in front:  # nothing dominates a front member
        assert not any(all(o <= f for o, f in zip(other, points[t])) and other != points[t]
                       for other in points.values())
    least_error = min(points[t][0] for t in front)
    eligible = [t for t in front if points[t][0] <= 1.1 * least_error]
    assert summary["best"]["trial"] == min(eligible, key=lambda t: points[t][1])
    assert "pareto.png" in summary["figures"]


@pytest.mark.processes
def test_killed_robust_study_resumes_every_trial_and_condition_once(tmp_path, engine):
    """study.sh's process on the module's cluster killed (SIGKILL) once cases are recorded,
    then --resume: every trial and every (trial, condition) recorded exactly once, the cases
    recorded before the kill kept as they were, every Optuna trial finished."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    spec = robust_spec(trials=12, duration=0.3)
    spec["tune"]["conditions"]["grid"]["joint_damping[1]"] = [0.0, 10.0, 20.0]
    path = write(tmp_path, "killed", spec)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "adaptive_control_ros.studies", str(path), "--out", str(out),
               "--scheduler", engine.cluster.scheduler_address, "--no-confirm"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        end = time.monotonic() + 180
        while not ((out / "trials.jsonl").is_file() and len(lines(out)) >= 8):
            assert proc.poll() is None and time.monotonic() < end, "no 8 lines recorded"
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    kept = lines(out)
    assert len([r for r in kept if r.get("kind") != "case"]) < 13, "finished before the kill"
    resumed = subprocess.run(command + ["--resume"], capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    final = lines(out)
    assert final[: len(kept)] == kept  # what finished before the kill, unchanged
    trial_ids = [str(r["trial"]) for r in final if r.get("kind") != "case"]
    assert sorted(trial_ids) == sorted(["baseline", *map(str, range(12))])
    ran = [r for r in final if r.get("kind") != "case" and r["status"] != "refused"]
    case_ids = [(str(r["trial"]), r["condition"]) for r in final if r.get("kind") == "case"]
    assert len(case_ids) == len(set(case_ids)) == 3 * len(ran)
    study = optuna.load_study(study_name="tiny_robust", storage=JournalStorage(
        JournalFileBackend(str(out / "optuna.journal"))))
    assert len(study.trials) == 12 and all(t.state.is_finished() for t in study.trials)


@pytest.mark.processes
def test_clamp_warning_in_the_reason_column(tmp_path, engine):
    """arm3's fixed PID with K = 1500 (beyond the 1 ms sampled-data limit) and limit_action
    clamp runs clamped: its point is ok, with the law's warning in trials.csv's reason; the
    point within the limit has none."""
    import csv

    spec = {"name": "clamped", "plant": {"file": "plant_sim_ros/config/arm3_choi.yaml"},
            "reference": {"file": "trajectory_ros/config/arm_lines.yaml"}, "duration": 0.2,
            "metric": {"window": [0.0, 0.2], "diverged_above": 3.0},
            "sweep": {"laws": [{"name": "pid", "file": "adaptive_control_ros/config/arm3_pid.yaml",
                                "set": {"limit_action": "clamp"}}],
                      "grid": {"K": [157.0, 1500.0]}}}
    summary = run_study(load_spec(write(tmp_path, "clamp", spec)), tmp_path / "out", engine=engine)
    assert summary["status"] == {"ok": 2}
    with (tmp_path / "out" / "trials.csv").open() as f:
        rows = {float(r["K"]): r for r in csv.DictReader(f)}
    assert rows[157.0]["reason"] == ""
    assert "clamped" in rows[1500.0]["reason"], rows[1500.0]


def test_confirmation_difference_absolute_below_one_relative_above():
    """The UR5's confirmation: the effort rate (u_k - u_{k-1}) / T of the bag and of the
    in-process run differ by 6.6e-8 on 138.8 (the efforts' last digits times 1 / T = 1000):
    4.7e-10 relative, within 1e-9; an error metric below 1 is compared absolutely."""
    from adaptive_control_ros.studies.metrics import largest_difference

    bag = {"rms_effort_rate": 138.77408737954391, "rms_position_error": 1.6752416101421593e-4}
    run = {"rms_effort_rate": 138.7740874453675, "rms_position_error": 1.675241610159787e-4}
    assert largest_difference(bag, run, tuple(bag)) == pytest.approx(4.74e-10, rel=1e-2)
    assert largest_difference({"rms_position_error": 0.5}, {"rms_position_error": 0.5 + 2e-9},
                              ("rms_position_error",)) == pytest.approx(2e-9, rel=1e-6)
