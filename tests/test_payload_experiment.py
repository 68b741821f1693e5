"""scripts/experiments/ur5_payload.sh, shortened (0.4 s, the 2 kg pick-up at 0.2 s), run as
all.sh runs it, and its claims (scripts/experiments/claims.py) computed from the bags: the
pick-up time and payload are the bag's settings, the tool error is the bag's loop (the same
numbers as an in-process run of the same settings), the frozen law implies no mass."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptive_control_ros.build import build_law, build_plant, build_reference, ros_parameters
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.runner import run_closed_loop
from msgs_schema.testing import require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
DURATION, PICKUP = 0.4, 0.2
sys.path.insert(0, str(ROOT / "scripts" / "experiments"))
import claims  # noqa: E402


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    require_isolated_network()  # already isolated: the script runs with --no-isolation
    out = tmp_path_factory.mktemp("payload")
    env = {**os.environ, "UR5_PAYLOAD_DURATION": str(DURATION), "UR5_PAYLOAD_AT": str(PICKUP)}
    done = subprocess.run(["bash", str(ROOT / "scripts/experiments/ur5_payload.sh"), "--out",
                           str(out / "ur5_payload"), "--no-isolation"],
                          capture_output=True, text=True, timeout=1200, env=env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return out


def _tool_error_inprocess(law: str) -> tuple[np.ndarray, np.ndarray]:
    """(t, |tool error|) of the script's case ``law`` in process: the same files and overrides."""
    config = ROOT / "adaptive_control_ros" / "config"
    plant = build_plant({**ros_parameters(ROOT / "plant_sim_ros/config/ur5.yaml", "plant"),
                         "payload_mass": 2.0, "payload_com": [0.0, 0.0, 0.05],
                         "payload_inertia": [0.0033333333333333335] * 3,
                         "payload_attach_time": PICKUP})
    overrides = {"a0_model_scale": 1.0}
    if law in ("indirect", "composite"):
        overrides.update(p0=[100.0], k0=30000.0, lambda0=300.0, lambda_f=100.0)
    controller = build_law({**ros_parameters(config / f"ur5_{law}.yaml", "controller"), **overrides})
    reference = build_reference(ros_parameters(ROOT / "trajectory_ros/config/ur5_fourier.yaml",
                                               "trajectory"))
    # one period more: the runner logs the states before each step, the bag the final one too
    log = run_closed_loop(plant, controller, reference, DURATION + 0.001)
    robot = RobotModel("ur5")
    return log.t, np.linalg.norm(robot.tool_positions(log.q) - robot.tool_positions(log.q_d), axis=1)


def test_every_claim_is_measured_from_the_bags(results):
    rows = claims.evaluate(results, ["ur5_payload"])
    assert len(rows) == 8
    for claim, measured, holds in rows:
        assert "cannot be measured" not in measured and "not run" not in measured, measured
        assert holds in (True, False, None)
    verdicts = [holds for _, _, holds in rows[4:7]]
    assert all(isinstance(v, bool) for v in verdicts)  # the three targets are judged


def test_figures_come_from_the_bag(results):
    r = claims.Results(results / "ur5_payload")
    frozen, composite = (claims._payload_figures(r, law) for law in ("computed_torque", "composite"))
    # the bag's settings, not the script's defaults (pick-up at 5 s)
    assert frozen["t_pick"] == pytest.approx(PICKUP) and frozen["mass"] == 2.0
    assert frozen["m_deadline"] == 0.0 and frozen["m_final"] == 0.0  # a^ fixed: no mass implied
    # before the pick-up the model is exact: the composite's estimate implies no payload yet
    from adaptive_control_ros.model.payload_map import implied_mass
    a = claims._arm_run(r.dir, "composite")
    _, mass, d_beta, beta0 = claims._payload(r, "composite")
    before = implied_mass(a["estimate"][a["t_estimate"] < PICKUP], beta0, d_beta, mass)
    assert np.abs(before).max() < 0.05
    # the tool errors are the loop's: those of the same case run in process
    for law, figures in (("computed_torque", frozen), ("composite", composite)):
        t, error = _tool_error_inprocess(law)
        keep = t >= PICKUP - 1e-9
        assert figures["after"] == pytest.approx(np.sqrt(np.mean(error[keep] ** 2)), rel=1e-9)
        assert figures["before"] == pytest.approx(np.sqrt(np.mean(error[~keep] ** 2)), rel=1e-9)
    # the payload shows in the frozen law's error after the pick-up
    assert frozen["after"] > 2 * frozen["before"]


def test_results_page_section_has_the_anchor_table(results, tmp_path):
    page = tmp_path / "results.md"
    rows = claims.evaluate(results, ["ur5_payload"])
    text = claims.markdown(rows, results, page)
    assert "## ur5_payload" in text and "anchor: frozen at pick-up" in text
    assert "| tool position RMSE after the pick-up [mm] | 6.50 | 13.78 |" in text
