"""What a node says about the parameters it is given, started as a user starts it
(scripts/ros2run.sh): a name it does not declare is refused with the closest declared names
where it was meant for this node (``-p``, its own params-file section), a warning where it sits
under ``/**`` (a ``/**`` file shared by the plant, the trajectory and the controller still runs
the loop); ``-p kd:=50`` and ``-p kd:=50.0`` start the controller with kd 50 on every joint; a
params file that does not exist is one line naming it; ``--help`` prints the node's text and
starts nothing (the recorder records nothing)."""
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from msgs_schema.testing import require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
ROS2RUN = str(ROOT / "scripts/ros2run.sh")
CONTROLLER = ["adaptive_control_ros", "controller_node"]
COMPOSITE = str(ROOT / "adaptive_control_ros/config/tr_composite.yaml")
TIMEOUT = 120


@pytest.fixture(autouse=True)
def isolated():
    require_isolated_network()


def _refused(cmd, cwd=None) -> str:
    """Run a node that must refuse to start: exit code 2, its stderr."""
    proc = subprocess.run([ROS2RUN, *cmd], capture_output=True, text=True, timeout=TIMEOUT,
                          cwd=cwd)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    return proc.stderr


def test_a_p_typo_is_refused_with_the_closest_names():
    err = _refused([*CONTROLLER, "--ros-args", "--params-file", COMPOSITE, "-p", "lamda:=5.0"])
    assert "refused to start: lamda (from -p lamda:=5.0) is not a parameter of /controller; " \
           "closest: lam" in err


def test_a_typo_in_the_nodes_own_section_is_refused(tmp_path):
    own = tmp_path / "controller.yaml"
    own.write_text(yaml.safe_dump({"controller": {"ros__parameters": {"kdd": [50.0, 50.0]}}}))
    err = _refused([*CONTROLLER, "--ros-args", "--params-file", COMPOSITE, "--params-file",
                    str(own)])
    assert f"kdd (from {own}, section controller) is not a parameter of /controller; " \
           "closest: kd" in err


def test_a_missing_params_file_is_one_line(tmp_path):
    """The node's own line, started without ros2run.sh (which says the same before it)."""
    from msgs_schema.testing import executable

    proc = subprocess.run([str(executable(*CONTROLLER)), "--ros-args", "--params-file",
                           str(tmp_path / "nope.yaml")], capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [f"controller_node: no params file {tmp_path / 'nope.yaml'}"]


def test_a_wrong_type_says_what_is_accepted():
    err = _refused([*CONTROLLER, "--ros-args", "--params-file", COMPOSITE, "-p", "kd:=fast"])
    assert "kd: 'fast' (string) is not accepted: kd takes one number (for all) or a list of " \
           "numbers" in err


def test_help_prints_the_text_and_records_nothing(tmp_path):
    proc = subprocess.run([ROS2RUN, "adaptive_control_ros", "bag_recorder", "--help"],
                          capture_output=True, text=True, timeout=TIMEOUT, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: bag_recorder [--ros-args")
    assert "record topics as raw CDR into a rosbag2 directory" in proc.stdout
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["50", "50.0", "file"])
def test_one_kd_on_the_command_line_is_kd_on_every_joint(value, tmp_path):
    """``-p kd:=50``, ``-p kd:=50.0`` or ``kd: 50`` in a params file: the node's kd is [50.0]
    and its law steps as the law built with kd = [50, 50] (and not as with the file's
    [100, 100])."""
    import rclpy

    from adaptive_control_ros.build import build_law, ros_parameters
    from adaptive_control_ros.nodes.controller_node import ControllerNode

    override = ["-p", f"kd:={value}"]
    if value == "file":
        own = tmp_path / "kd.yaml"
        own.write_text("controller:\n  ros__parameters:\n    kd: 50\n")
        override = ["--params-file", str(own)]
    rclpy.init()
    try:
        node = ControllerNode(cli_args=["--ros-args", "--params-file", COMPOSITE, *override],
                              use_global_arguments=False)
        assert node.get_parameter("kd").value == [50.0]
        values = ros_parameters(COMPOSITE, "controller")
        efforts = {}
        for name, law in (("node", node.law), ("kd 50", build_law({**values, "kd": [50.0, 50.0]})),
                          ("file", build_law(values))):
            efforts[name] = law.compute(np.array([0.1, -0.2]), np.zeros(2), np.zeros(2),
                                        np.zeros(2), np.zeros(2), np.zeros(2)).copy()
        node.destroy_node()
    finally:
        rclpy.shutdown()
    np.testing.assert_array_equal(efforts["node"], efforts["kd 50"])
    assert not np.allclose(efforts["node"], efforts["file"])


def test_a_shared_section_starts_every_node(tmp_path):
    """One ``/**`` file with the plant's, the trajectory's and the controller's parameters,
    given to all three: each warns about the others' names and the loop runs to stop_after."""
    merged = {}
    for path in ("plant_sim_ros/config/tr_robot.yaml", "trajectory_ros/config/tr_circle.yaml",
                 "adaptive_control_ros/config/tr_composite.yaml"):
        for section in yaml.safe_load((ROOT / path).read_text()).values():
            merged.update(section["ros__parameters"])
    shared = tmp_path / "all.yaml"
    shared.write_text(yaml.safe_dump({"/**": {"ros__parameters": merged}}))
    args = ["--ros-args", "--params-file", str(shared)]
    logs = {name: tmp_path / f"{name}.log" for name in ("trajectory", "controller", "plant")}
    procs = {
        "trajectory": ["trajectory_ros", "trajectory_node", *args],
        "controller": [*CONTROLLER, *args],
        "plant": ["plant_sim_ros", "plant_node", *args, "-p", "stop_after:=0.05",
                  "-p", "wait_for_subscribers:=2"],
    }
    running = {}
    try:
        for name, cmd in procs.items():
            running[name] = subprocess.Popen([ROS2RUN, *cmd], stdout=logs[name].open("w"),
                                             stderr=subprocess.STDOUT)
        assert running["plant"].wait(TIMEOUT) == 0, logs["plant"].read_text()
    finally:
        for proc in running.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            proc.wait(TIMEOUT)
    for name in ("trajectory", "controller"):
        assert running[name].returncode == 0, logs[name].read_text()
    text = {name: log.read_text() for name, log in logs.items()}
    assert "stop_after reached: 50 steps" in text["plant"]
    section = f"from {shared}, section /**"
    assert f"kd ({section}) is not a parameter of /plant" in text["plant"]
    assert f"joint_damping ({section}) is not a parameter of /controller" not in text["controller"]
    assert f"initial_position ({section}) is not a parameter of /controller" in text["controller"]
    assert f"radius ({section}) is not a parameter of /controller" in text["controller"]
    assert f"kd ({section}) is not a parameter of /trajectory" in text["trajectory"]
