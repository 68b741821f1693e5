"""The tune's confirmation: the chosen gains through the ROS lockstep graph at the nominal case
and, for a robust tune, at their worst condition.

scripts/studies/confirm.sh (the experiments' lib.sh: recorder, trajectory, controller and plant
nodes with the parameter files written here, in a loopback-only namespace) records each run
into DIR/confirmation/CASE/best/bag; its metrics, read back from the bag, are compared with the
in-process run's (the trial's case on a worker; at the nominal case of a robust tune, a run in
this process): they agree to ``TOLERANCE`` (absolute for metrics below 1, relative above:
``metrics.largest_difference``) or the confirmation says by how much not.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import yaml

from ..model.robot_model import RobotModel
from .metrics import largest_difference, metrics_of_bag
from .outputs import cases_of
from .plan import case_of
from .spec import METRICS, REPOSITORY, Spec
from .trial import Case, run_case

TOLERANCE = 1e-9
SCRIPT = REPOSITORY / "scripts" / "studies" / "confirm.sh"


def _params_file(path: Path, node: str, values: dict) -> Path:
    path.write_text(yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=False))
    return path


def confirm(spec: Spec, law: dict, record: dict, records: dict, out: Path,
            isolate: bool = True) -> dict:
    """``law`` (best.yaml's parameters, of trial ``record``) on the graph at the nominal case
    and at the record's worst condition; {"ok": both agree, "nominal": ..., "worst": ...}."""
    runs = {}
    if spec.robust:
        runs["nominal"] = (case_of(spec, law, {}), None)
        worst = record["worst_condition"]
        runs["worst"] = (case_of(spec, law, spec.conditions[worst]),
                         cases_of(records, record["trial"])[worst])
    else:
        runs["nominal"] = (case_of(spec, law, {}), record)
    result = {name: confirm_case(spec, case, reference, Path(out) / "confirmation" / name, isolate)
              for name, (case, reference) in runs.items()}
    if spec.robust:
        result["worst"]["condition"] = spec.conditions[record["worst_condition"]]
    return {"ok": all(r["ok"] for r in result.values()), **result}


def confirm_case(spec: Spec, case: Case, reference, out: Path, isolate: bool) -> dict:
    """One case on the graph into ``out`` (absolute: confirm.sh runs in a folder of its own);
    its bag's metrics against ``reference``'s (None: the case run in this process)."""
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    plant = _params_file(out / "plant.yaml", "plant", {**case.plant, "mode": "lockstep"})
    trajectory = _params_file(out / "trajectory.yaml", "trajectory",
                              {**case.reference, "use_sim_time": True})
    controller = _params_file(out / "controller.yaml", "controller", case.law)
    command = ["bash", str(SCRIPT), "--out", str(out), *([] if isolate else ["--no-isolation"]),
               str(plant), str(trajectory), str(controller), repr(spec.duration)]
    proc = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    (out / "confirm.log").write_text(proc.stdout)
    if proc.returncode != 0:
        return {"ok": False,
                "reason": f"confirm.sh exited {proc.returncode}; see {out}/confirm.log"}
    if reference is None:
        reference = run_case(case)
    bag = out / "best" / "bag"
    period = float(case.plant.get("control_period", 0.001))
    joints = RobotModel(case.law.get("model", "tr_robot")).joint_names
    measured = metrics_of_bag(bag, joints, spec.metric, spec.duration, period)
    difference = largest_difference(measured, reference)
    return {"ok": difference <= TOLERANCE, "bag": str(bag), "metrics": measured,
            "trial_metrics": {m: reference[m] for m in METRICS},
            "largest_difference": difference, "tolerance": TOLERANCE}
