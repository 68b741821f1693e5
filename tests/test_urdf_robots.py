"""URDF arms (UR5, Panda of example-robot-data): one file read by MuJoCo for the plant and by
Pinocchio for the controller; the dynamics agree; unusable URDFs are refused with the reason."""
import subprocess
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from msgs_schema.mujoco_model import COLLISION_GROUP, mujoco_model
from msgs_schema.pinocchio_model import pinocchio_model
from msgs_schema.robot_descriptions import (
    DescriptionError, describe, model_error, urdf_effort_limits,
)
from msgs_schema.testing import executable
from plant_sim_ros.plant import MujocoPlant

ARMS = ("ur5", "panda")
READY = {"ur5": [0.0, -1.2, 1.4, -1.8, -1.57, 0.0],
         "panda": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}
"""Poses inside every joint limit (Panda's q = 0 is outside joints 4 and 6)."""


def _mass_matrix(model, data, q):
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


@pytest.mark.parametrize("arm", ARMS)
def test_mujoco_and_pinocchio_dynamics_equal_at_random_states(arm):
    plant = MujocoPlant(arm, stepped=False)
    model = pinocchio_model(arm)
    data = model.createData()
    m, d = plant.model, plant.data
    assert model.nv == m.nv == m.nu == {"ur5": 6, "panda": 7}[arm]
    assert [model.names[i] for i in range(1, model.njoints)] == plant.joint_names
    rng = np.random.default_rng(24)
    M_mj = np.zeros((m.nv, m.nv))
    for _ in range(20):
        q, v = rng.uniform(-2, 2, m.nv), rng.uniform(-2, 2, m.nv)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M_mj)
        np.testing.assert_allclose(_mass_matrix(model, data, q), M_mj, rtol=0, atol=1e-9)
        np.testing.assert_allclose(pin.rnea(model, data, q, v, np.zeros(m.nv)), d.qfrc_bias,
                                   rtol=0, atol=1e-9)


@pytest.mark.parametrize("arm", ARMS)
def test_free_fall_from_rest_matches_pinocchio_forward_dynamics(arm):
    """100 steps of 1 ms with zero effort: MuJoCo's semi-implicit Euler (joint damping taken
    implicitly: (M + h D) a = -b - D v) against the same integrator on Pinocchio's M and b."""
    plant = MujocoPlant(arm, initial_position=READY[arm])
    model = pinocchio_model(arm)
    data = model.createData()
    h = plant.model.opt.timestep
    damping = plant.model.dof_damping.copy()
    assert arm != "panda" or np.all(damping == 0.003)  # the URDF's <dynamics damping>
    q, v = np.array(READY[arm], float), np.zeros(model.nv)
    for _ in range(100):
        plant.step(np.zeros(plant.n_actuators))
        bias = pin.rnea(model, data, q, v, np.zeros(model.nv))
        a = np.linalg.solve(_mass_matrix(model, data, q) + h * np.diag(damping),
                            -bias - damping * v)
        v = v + h * a
        q = q + h * v
    assert np.abs(plant.position - READY[arm]).max() > 1e-3  # it fell
    np.testing.assert_allclose(plant.position, q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant.velocity, v, rtol=0, atol=1e-8)


@pytest.mark.parametrize("arm", ARMS)
def test_motors_at_the_urdf_effort_limits_meshes_visible_contacts_off(arm):
    description = describe(arm)
    m = mujoco_model(arm)
    limits = urdf_effort_limits(description)
    names = [m.joint(i).name for i in range(m.njnt)]
    assert [m.actuator(a).name for a in range(m.nu)] == names
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], [limits[n] for n in names])
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    visible = (m.geom_group < COLLISION_GROUP) & (m.geom_type != mujoco.mjtGeom.mjGEOM_PLANE)
    assert np.all(m.geom_type[visible] == mujoco.mjtGeom.mjGEOM_MESH) and visible.sum() >= 6
    assert np.all(m.geom_type[m.geom_bodyid == 0] == mujoco.mjtGeom.mjGEOM_PLANE)  # the floor
    with_contacts = mujoco_model(arm, contacts=True)
    assert np.any(with_contacts.geom_contype[with_contacts.geom_group == COLLISION_GROUP] > 0)


def test_panda_fingers_locked_in_both_models_and_a_locked_angle_is_welded_there():
    m = mujoco_model("panda")
    assert "panda_finger_joint1" not in [m.joint(i).name for i in range(m.njnt)]
    assert m.neq == 0  # the fingers' <mimic> went with them
    # locking a hinge at an angle welds its body where the joint puts it, in both models
    bent = describe("ur5", locked_joints={"elbow_joint": 0.7})
    free = mujoco_model("ur5")
    welded = mujoco_model(bent)
    d_free, d_welded = mujoco.MjData(free), mujoco.MjData(welded)
    d_free.qpos[:] = [0.3, -0.5, 0.7, 0.2, 0.4, -0.1]
    d_welded.qpos[:] = [0.3, -0.5, 0.2, 0.4, -0.1]
    mujoco.mj_kinematics(free, d_free)
    mujoco.mj_kinematics(welded, d_welded)
    np.testing.assert_allclose(d_welded.xpos, d_free.xpos, rtol=0, atol=1e-12)
    reduced = pinocchio_model(bent)
    assert reduced.nv == 5
    full = pinocchio_model("ur5")
    fd, rd = full.createData(), reduced.createData()
    q = np.array([0.3, -0.5, 0.7, 0.2, 0.4, -0.1])
    np.testing.assert_allclose(pin.computeGeneralizedGravity(reduced, rd, np.delete(q, 2)),
                               np.delete(pin.computeGeneralizedGravity(full, fd, q), 2),
                               rtol=0, atol=1e-12)


# -- refusals ----------------------------------------------------------------------------------
LINK = """<link name="{name}">{inertial}<visual><geometry>{geometry}</geometry></visual></link>"""
INERTIAL = ('<inertial><mass value="1.0"/><origin xyz="0 0 0.1"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>')


def _urdf(tmp_path, joint_type="revolute", inertial=INERTIAL, geometry='<box size="0.1 0.1 0.1"/>'):
    text = f"""<robot name="two">
      {LINK.format(name="base", inertial="", geometry='<box size="0.2 0.2 0.05"/>')}
      {LINK.format(name="arm", inertial=inertial, geometry=geometry)}
      <joint name="j1" type="{joint_type}"><parent link="base"/><child link="arm"/>
        <axis xyz="0 1 0"/><limit effort="10" lower="-3" upper="3" velocity="2"/></joint>
    </robot>"""
    path = tmp_path / "two.urdf"
    path.write_text(text)
    ET.parse(path)  # well-formed
    return path


def test_a_usable_urdf_path_runs_and_dynamics_agree(tmp_path):
    path = _urdf(tmp_path)
    assert model_error(str(path)) is None
    plant = MujocoPlant(path)
    plant.step([0.0])
    assert plant.joint_names == ["j1"] and plant.default_effort_limit().tolist() == [10.0]
    from adaptive_control_ros.model.robot_model import RobotModel
    assert RobotModel(path).check_against_mujoco(samples=10, tol=1e-12) < 1e-12


@pytest.mark.parametrize("case, reason", [
    (dict(inertial=""), "link 'arm', moved by joint 'j1', has no <inertial>"),
    (dict(joint_type="floating"), "joint 'j1' is floating"),
    (dict(joint_type="continuous"), "joint 'j1' is continuous"),
    (dict(geometry='<mesh filename="package://nowhere/arm.stl"/>'),
     "mesh 'package://nowhere/arm.stl' of link 'arm' not found"),
])
def test_unusable_urdf_refused_with_the_reason(tmp_path, case, reason):
    path = _urdf(tmp_path, **case)
    assert reason in model_error(str(path))
    with pytest.raises(DescriptionError, match=reason.split("'")[0]):
        MujocoPlant(path)


@pytest.mark.ros
def test_plant_node_refuses_an_unusable_urdf_at_start_up(tmp_path):
    path = _urdf(tmp_path, inertial="")
    out = subprocess.run([str(executable("plant_sim_ros", "plant_node")), "--ros-args", "-p",
                          f"model:={path}"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    assert "has no <inertial> with a positive mass" in out.stderr


def test_a_robot_file_locks_joints_of_ones_own_urdf_for_every_node(tmp_path):
    urdf = _urdf(tmp_path)
    text = urdf.read_text().replace("</robot>", """
      <link name="tip">""" + INERTIAL + """</link>
      <joint name="j2" type="prismatic"><parent link="arm"/><child link="tip"/>
        <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit effort="5" lower="0" upper="0.1" velocity="1"/></joint>
    </robot>""")
    urdf.write_text(text)
    robot_file = tmp_path / "gripper_locked.yaml"
    robot_file.write_text("description: two.urdf\nlocked_joints: {j2: 0.05}\ntool_frame: tip\n")
    description = describe(str(robot_file))
    assert description.locked == {"j2": 0.05} and description.tool_frame == "tip"
    assert model_error(str(robot_file)) is None
    plant = MujocoPlant(str(robot_file))
    assert plant.joint_names == ["j1"] and plant.payload_frame == "tip"
    from adaptive_control_ros.model.robot_model import RobotModel
    robot = RobotModel(str(robot_file))
    assert robot.n == 1 and robot.check_against_mujoco(samples=10, tol=1e-12) < 1e-12
    # the tip is welded 0.05 m out along j2's axis: farther from j1 than at 0
    at_zero = MujocoPlant(str(tmp_path / "two.urdf"))
    assert plant.mass_matrix()[0, 0] > at_zero.mass_matrix()[0, 0]


@pytest.mark.parametrize("text, reason", [
    ("locked_joints: {j1: 0.0}\n", "a robot file needs 'description: FILE.urdf'"),
    ("description: two.urdf\ngripper: 1\n", "unknown key gripper"),
    ("description: two.urdf\nlocked_joints: {j9: 0.0}\n", "locked joint 'j9' is not a joint"),
    ("description: two.urdf\nlocked_joints: [j1]\n", "locked_joints must map joint names"),
])
def test_a_broken_robot_file_is_refused_with_the_reason(tmp_path, text, reason):
    _urdf(tmp_path)
    robot_file = tmp_path / "robot.yaml"
    robot_file.write_text(text)
    assert reason in model_error(str(robot_file))
