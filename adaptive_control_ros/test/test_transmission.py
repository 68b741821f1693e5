"""model.transmission: the law's efforts commanded in the ``joints`` order over the gear, and
the joints, gears and models it refuses, each with the reason."""
from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.model.transmission import Transmission, joints_error

TR_JOINTS = ["x", "phi"]


def test_commands_in_the_joints_order_over_the_gear():
    transmission = Transmission(["q1", "q2", "q3"], [3.0, 0.5, 1.0], joints=["q3", "q1", "q2"])
    effort = np.array([1.0, -2.0, 7.0])
    out = transmission.command(effort)
    np.testing.assert_array_equal(out, [7.0, 1.0 / 3.0, -4.0])
    assert transmission.command(2 * effort) is out  # one array, written in place
    np.testing.assert_array_equal(out, [14.0, 2.0 / 3.0, -8.0])
    np.testing.assert_array_equal(transmission.gear, [1.0, 3.0, 0.5])


def test_the_default_is_the_law_joints_in_their_order():
    transmission = Transmission(TR_JOINTS, [1.0, 1.0])
    assert transmission.joints == TR_JOINTS
    np.testing.assert_array_equal(transmission.command(np.array([0.25, -3.0])), [0.25, -3.0])


@pytest.mark.parametrize("joints, reason", [
    (["x", "theta"], "joints ['theta'] are not joints of the model (its joints: ['x', 'phi'])"),
    (["x", "phi", "x"], "joints ['x'] are named more than once"),
    (["phi"], "joints lack the model's joints ['x']: the law drives every joint of its model"),
])
def test_joints_refused_with_the_reason(joints, reason):
    assert joints_error(joints, TR_JOINTS) == reason
    with pytest.raises(ValueError, match="^" + re.escape(f"tr_robot.xml: {reason}")):
        Transmission(TR_JOINTS, [1.0, 1.0], joints, label="tr_robot.xml")
    assert joints_error(["phi", "x"], TR_JOINTS) is None


@pytest.mark.parametrize("gear", [[1.0, 0.0], [1.0, np.inf], [1.0]])
def test_a_gear_of_zero_inf_or_the_wrong_length_is_refused(gear):
    with pytest.raises(ValueError, match="one finite nonzero value per joint"):
        Transmission(TR_JOINTS, gear)


def test_of_model_reads_the_gear_and_refuses_an_underactuated_model(tmp_path):
    robot = RobotModel("tr_robot")
    source = robot.path.read_text().replace('joint="phi"/>', 'joint="phi" gear="0.5"/>')
    geared = tmp_path / "tr_robot.xml"
    geared.write_text(source)
    transmission = Transmission.of_model(mujoco.MjModel.from_xml_path(str(geared)), TR_JOINTS,
                                         ["phi", "x"])
    np.testing.assert_array_equal(transmission.command(np.array([2.0, 3.0])), [6.0, 2.0])
    flexible = RobotModel("xy_table_flexible", check=False)
    with pytest.raises(ValueError, match="the laws drive every joint, one actuator each"):
        Transmission.of_model(flexible.mj_model, flexible.joint_names, label="flexible")


def test_build_law_refuses_joints_the_model_lacks_and_takes_them_in_any_order():
    from adaptive_control_ros.build import build_law

    values = {"controller": "pid", "model": "tr_robot"}
    with pytest.raises(ValueError, match=re.escape("joints ['theta'] are not joints of the model")):
        build_law({**values, "joints": ["x", "theta"]})
    assert build_law({**values, "joints": ["phi", "x"]}).n == 2
