"""The wrong-inertials URDF (model/perturb.py): same kinematics, masses and inertias scaled by
the seeded factors, locked joints fixed, base parameters comparable with the true model's."""
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from adaptive_control_ros.model.perturb import link_factors, main, write_scaled_urdf
from adaptive_control_ros.model.regressor import Regressor
from adaptive_control_ros.model.robot_model import RobotModel
from msgs_schema.robot_descriptions import describe, model_error


def _inertials(path):
    root = ET.parse(path).getroot()
    return {link.get("name"): (float(link.find("inertial/mass").get("value")),
                               np.array([float(link.find("inertial/inertia").get(k)) for k in
                                         ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]),
                               link.find("inertial/origin").get("xyz"))
            for link in root.findall("link") if link.find("inertial") is not None}


def test_factors_are_seeded_and_in_range():
    links = [f"l{i}" for i in range(200)]
    a, b = link_factors(links, 3), link_factors(links, 3)
    assert a == b and a != link_factors(links, 4)
    values = np.array(list(a.values()))
    assert values.min() >= 0.5 and values.max() <= 1.5 and values.max() - values.min() > 0.9
    with pytest.raises(ValueError, match="0 < low <= high"):
        link_factors(links, 0, 1.5, 0.5)
    with pytest.raises(ValueError, match="0 < low <= high"):
        link_factors(links, 0, 0.0, 1.0)


@pytest.mark.parametrize("model, tool", [("panda", "panda_hand_tcp"), ("ur5", "tool0")])
def test_scaled_urdf_keeps_kinematics_and_scales_each_link(tmp_path, model, tool):
    out = tmp_path / f"{model}_wrong.urdf"
    factors = write_scaled_urdf(model, out, seed=7)
    assert model_error(str(out)) is None  # meshes found from the new folder
    true, wrong = _inertials(describe(model).path), _inertials(out)
    assert set(factors) == set(true) == set(wrong)
    for link, f in factors.items():
        assert wrong[link][0] == pytest.approx(f * true[link][0], rel=1e-12)
        np.testing.assert_allclose(wrong[link][1], f * true[link][1], rtol=1e-12, atol=0)
        assert wrong[link][2] == true[link][2]  # centre of mass kept
    # the copy read from its path: the plant's joints (Panda's fingers fixed), the same
    # kinematics, and a model MuJoCo and Pinocchio agree on (RobotModel checks)
    w, t = RobotModel(out), RobotModel(model)
    assert w.joint_names == t.joint_names and w.n == t.n
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-1, 1, t.n)
        for r in (w, t):
            pin.framesForwardKinematics(r.model, r.data, q)
        np.testing.assert_allclose(w.data.oMf[w.model.getFrameId(tool)].homogeneous,
                                   t.data.oMf[t.model.getFrameId(tool)].homogeneous, atol=1e-12)
    # the same base parameters (names and B), with other values
    rw, rt = Regressor(w), Regressor(t)
    assert rw.names == rt.names
    np.testing.assert_allclose(rw.structure.base_matrix, rt.structure.base_matrix, atol=1e-9)
    beta_w, beta_t = rw.model_parameters(), rt.model_parameters()
    assert 0.05 < np.linalg.norm(beta_w - beta_t) / np.linalg.norm(beta_t) < 0.5


def test_locked_joint_at_a_position_is_fixed_there(tmp_path):
    """A finger locked at 0.03 m: the fixed copy puts the finger where the reduced model does."""
    from adaptive_control_ros.model.perturb import scaled_urdf_text
    from msgs_schema.pinocchio_model import pinocchio_model

    d = describe("panda", {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.02})
    out = tmp_path / "fingers.urdf"
    out.write_text(scaled_urdf_text(d, {}))
    fixed, reduced = pinocchio_model(str(out)), pinocchio_model(d)
    q = np.random.default_rng(2).uniform(-1, 1, reduced.nq)
    poses = []
    for m in (fixed, reduced):
        data = m.createData()
        pin.framesForwardKinematics(m, data, q)
        poses.append([data.oMf[m.getFrameId(f)].homogeneous.copy()
                      for f in ("panda_leftfinger", "panda_rightfinger")])
    np.testing.assert_allclose(poses[0], poses[1], atol=1e-12)


def test_refusals_name_the_problem(tmp_path, capsys):
    with pytest.raises(ValueError, match="not a URDF robot"):
        write_scaled_urdf("arm3", tmp_path / "x.urdf", seed=0)
    assert main(["panda", str(tmp_path / "y.urdf"), "--low", "2", "--high", "1"]) == 2
    assert "0 < low <= high" in capsys.readouterr().err
    assert not (tmp_path / "y.urdf").exists()
