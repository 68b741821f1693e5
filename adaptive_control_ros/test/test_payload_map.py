"""A payload's image in the base parameters (model/payload_map.py): Y d_beta is the torque the
payload adds (the plant's MuJoCo model with the payload attached, against without it),
and the implied mass reads it back."""
import mujoco
import numpy as np
import pytest

from adaptive_control_ros.model.payload_map import implied_mass, orthogonal_fraction, payload_base_change
from adaptive_control_ros.model.regressor import Regressor
from adaptive_control_ros.model.robot_model import RobotModel
from plant_sim_ros.plant import MujocoPlant

MASS, COM, INERTIA = 2.0, [0.01, -0.02, 0.05], np.diag([0.004, 0.003, 0.002])


@pytest.mark.parametrize("model", ["ur5", "panda"])
def test_regressor_times_the_change_is_the_payload_torque(model):
    robot = RobotModel(model)
    d_beta = payload_base_change(robot, MASS, COM, INERTIA)
    regressor = Regressor(robot)
    loaded = MujocoPlant.from_parameters({"model": model, "payload_mass": MASS, "payload_com": COM,
                                          "payload_inertia": np.diag(INERTIA).tolist(),
                                          "payload_attach_time": 0.0}).model
    bare = MujocoPlant.from_parameters({"model": model}).model
    rng = np.random.default_rng(0)

    def inverse(m, q, dq, ddq):  # the plant's torque for q'' (joint damping included)
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:], d.qacc[:] = q, dq, ddq
        mujoco.mj_inverse(m, d)
        return d.qfrc_inverse.copy()

    for _ in range(5):
        q, dq, ddq = rng.uniform(-1, 1, (3, robot.n))
        added = inverse(loaded, q, dq, ddq) - inverse(bare, q, dq, ddq)
        # Slotine-Li regressor with q_r' = q', q_r'' = q'': Y a = M q'' + C q' + g
        np.testing.assert_allclose(regressor.slotine_li(q, dq, dq, ddq) @ d_beta, added,
                                   atol=1e-9 * max(1.0, np.abs(added).max()))
    assert np.abs(added).max() > 1.0  # 2 kg on the tool: newtons metres, not noise


def test_implied_mass_reads_the_payload_back():
    robot = RobotModel("ur5")
    d_beta = payload_base_change(robot, MASS, COM, INERTIA)
    beta0 = Regressor(robot).model_parameters()
    estimates = np.vstack([beta0, beta0 + d_beta, beta0 + 0.5 * d_beta])
    np.testing.assert_allclose(implied_mass(estimates, beta0, d_beta, MASS), [0.0, 2.0, 1.0], atol=1e-12)
    assert orthogonal_fraction(beta0 + d_beta, beta0, d_beta) < 1e-12
    other = np.zeros_like(d_beta)
    other[np.flatnonzero(d_beta == 0)[0]] = 1.0  # a parameter the payload does not touch
    assert implied_mass(beta0 + other, beta0, d_beta, MASS) == pytest.approx(0.0, abs=1e-12)
    assert orthogonal_fraction(beta0 + other, beta0, d_beta) == pytest.approx(1.0)


def test_a_frame_that_is_not_there_is_refused():
    with pytest.raises(ValueError, match="'nowhere' is not a frame"):
        payload_base_change(RobotModel("ur5"), MASS, COM, INERTIA, frame="nowhere")
