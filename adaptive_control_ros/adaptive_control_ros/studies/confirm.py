"""The tune's confirmation: the best gains once through the ROS lockstep graph.

scripts/studies/confirm.sh (the experiments' lib.sh: recorder, trajectory, controller and plant
nodes with the parameter files written here, in a loopback-only namespace) records the run into
DIR/confirmation/best/bag; its metrics, read back from the bag, are compared with the trial's
(in-process, on a worker): they agree to ``TOLERANCE`` or the confirmation says by how much not.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import yaml

from ..model.robot_model import RobotModel
from .metrics import largest_difference, metrics_of_bag
from .spec import METRICS, REPOSITORY, Spec

TOLERANCE = 1e-9
SCRIPT = REPOSITORY / "scripts" / "studies" / "confirm.sh"


def _params_file(path: Path, node: str, values: dict) -> Path:
    path.write_text(yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=False))
    return path


def confirm(spec: Spec, law: dict, record: dict, out: Path, isolate: bool = True) -> dict:
    """Run ``law`` (controller_node parameters, e.g. best.yaml's) on the graph; the bag's
    metrics against ``record``'s."""
    out = out / "confirmation"
    out.mkdir(parents=True, exist_ok=True)
    plant = _params_file(out / "plant.yaml", "plant", {**spec.plant, "mode": "lockstep"})
    trajectory = _params_file(out / "trajectory.yaml", "trajectory",
                              {**spec.reference, "use_sim_time": True})
    controller = _params_file(out / "controller.yaml", "controller", law)
    command = ["bash", str(SCRIPT), "--out", str(out), *([] if isolate else ["--no-isolation"]),
               str(plant), str(trajectory), str(controller), repr(spec.duration)]
    proc = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    (out / "confirm.log").write_text(proc.stdout)
    if proc.returncode != 0:
        return {"ok": False, "reason": f"confirm.sh exited {proc.returncode}; see {out}/confirm.log"}
    bag = out / "best" / "bag"
    period = float(spec.plant.get("control_period", 0.001))
    joints = RobotModel(law.get("model", "tr_robot")).joint_names
    measured = metrics_of_bag(bag, joints, spec.metric, spec.duration, period)
    difference = largest_difference(measured, record)
    return {"ok": difference <= TOLERANCE, "bag": str(bag), "metrics": measured,
            "trial_metrics": {m: record[m] for m in METRICS},
            "largest_difference": difference, "tolerance": TOLERANCE}
