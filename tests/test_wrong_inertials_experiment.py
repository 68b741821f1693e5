"""scripts/experiments/panda_wrong_inertials.sh, shortened to 0.3 s, and its claims
(scripts/experiments/claims.py) computed from the bags: the controller started from the wrong
file's base parameters (in the bag), the distances are to the true model's, the tool errors are
the loop's (those of the same case in process)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptive_control_ros.build import build_law, build_plant, build_reference, ros_parameters
from adaptive_control_ros.model.regressor import Regressor
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.runner import run_closed_loop
from msgs_schema.testing import require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
DURATION, SINCE = 0.3, 0.1
KD = [30.0, 30.0, 7.5, 30.0, 1.5, 1.5, 1.5]
sys.path.insert(0, str(ROOT / "scripts" / "experiments"))
import claims  # noqa: E402


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    require_isolated_network()  # already isolated: the script runs with --no-isolation
    out = tmp_path_factory.mktemp("wrong")
    done = subprocess.run(["bash", str(ROOT / "scripts/experiments/panda_wrong_inertials.sh"),
                           "--out", str(out / "panda_wrong_inertials"), "--no-isolation"],
                          capture_output=True, text=True, timeout=1200,
                          env={**os.environ, "PANDA_WRONG_DURATION": str(DURATION)})
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return out


def _tool_error_inprocess(law: str, wrong: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, |tool error|) of the script's case ``law`` in process, the bag's final state too."""
    plant = build_plant(ros_parameters(ROOT / "plant_sim_ros/config/panda.yaml", "plant"))
    values = ros_parameters(ROOT / f"adaptive_control_ros/config/panda_{law}.yaml", "controller")
    law = build_law({**values, "model": str(wrong), "a0_model_scale": 1.0, "kd": KD})
    reference = build_reference(ros_parameters(ROOT / "trajectory_ros/config/panda_fourier.yaml",
                                               "trajectory"))
    log = run_closed_loop(plant, law, reference, DURATION + 0.001)
    robot = RobotModel("panda")
    return log.t, np.linalg.norm(robot.tool_positions(log.q) - robot.tool_positions(log.q_d), axis=1)


def test_claims_start_from_the_wrong_file_and_measure_against_the_true_model(results):
    rows = claims.evaluate(results, ["panda_wrong_inertials"])
    assert len(rows) == 5
    for _, measured, _ in rows:
        assert "cannot be measured" not in measured and "not run" not in measured, measured
    r = claims.Results(results / "panda_wrong_inertials")
    wrong = r.dir / "panda_wrong.urdf"
    beta_wrong = Regressor(RobotModel(wrong)).model_parameters()
    beta_true = Regressor(RobotModel("panda")).model_parameters()
    distance = np.linalg.norm(beta_wrong - beta_true) / np.linalg.norm(beta_true)
    assert distance > 0.05
    for law in claims.PAYLOAD_LAWS:
        a = claims._arm_run(r.dir, law)
        np.testing.assert_allclose(a["estimate"][0], beta_wrong, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(a["true_parameters"], beta_true)
        f = claims._panda_figures(r, law, since=SINCE)
        assert f["start"] == pytest.approx(distance, rel=1e-9)
    frozen = claims._panda_figures(r, "computed_torque", since=SINCE)
    assert frozen["end"] == frozen["start"]  # a^ fixed
    for law in ("computed_torque", "composite"):
        t, error = _tool_error_inprocess(law, wrong)
        keep = t >= SINCE - 1e-9
        assert claims._panda_figures(r, law, since=SINCE)["tool"] == pytest.approx(
            np.sqrt(np.mean(error[keep] ** 2)), rel=1e-9)


def test_page_lists_the_seeded_factors(results, tmp_path):
    from adaptive_control_ros.model.perturb import link_factors

    notes = claims._panda_notes(claims.Results(results / "panda_wrong_inertials"))
    factors = link_factors(["panda_link0", "panda_link1"], seed=0)
    text = "\n".join(notes)
    assert f"panda_link0 {factors['panda_link0']:.3f}, panda_link1 {factors['panda_link1']:.3f}" in text
