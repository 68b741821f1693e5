"""The robust law (Nicosia-Tomei 1993, Theorem 1) in the ROS graph (issue 5): plant, trajectory
and controller nodes in lockstep on arm3's six-line path at 1 ms; k1 raised from 0 to 50 through
the standard set_parameters service mid-run lowers the error that follows, and values beyond the
sampled-data limit or out of range are refused with their reason, the old value kept."""
from pathlib import Path

import numpy as np
import pytest

from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until

ROOT = Path(__file__).resolve().parents[2]
CONTROLLER = ROOT / "adaptive_control_ros" / "config" / "arm3_robust.yaml"
PLANT = ROOT / "plant_sim_ros" / "config" / "arm3.yaml"
TRAJECTORY = ROOT / "trajectory_ros" / "config" / "arm_lines.yaml"
SWITCH, END = 3.0, 6.0          # k1 raised after the first pass of the hexagon (period 3 s)
pytestmark = pytest.mark.ros


rclpy_context = pytest.fixture(scope="module")(rclpy_for_module)


@pytest.fixture
def ros(rclpy_context):
    import rclpy

    node = rclpy.create_node("pid_node_test")
    yield node
    node.destroy_node()


def test_raising_k1_mid_run_lowers_the_error_and_bad_values_are_refused(ros, tmp_path):
    from rclpy.parameter import Parameter
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.parameter_client import AsyncParameterClient

    from msgs_schema.parameter_calls import call_again, call_until_taken, set_parameter
    from std_msgs.msg import Float64MultiArray

    from msgs_schema import qos, topics
    from msgs_schema.layouts import PLANT_STATUS_LAYOUT, controller_state_layout
    from trajectory_ros.generators import make_trajectory

    layout = controller_state_layout(3, 0, 1)
    states = []
    ros.create_subscription(Float64MultiArray, topics.CONTROLLER_STATE,
                            lambda msg: states.append(layout.decode(msg)), qos.LOOP)
    status = []
    ros.create_subscription(Float64MultiArray, topics.PLANT_STATUS,
                            lambda msg: status.append(PLANT_STATUS_LAYOUT.decode(msg)), qos.LOOP)
    start = make_trajectory("arm_lines", "arm3")(0.0)[0]   # the path's first way-point
    from std_srvs.srv import Trigger

    plant_args = ["--ros-args", "--params-file", str(PLANT), "-p", f"stop_after:={END}",
                  "-p", "wait_for_subscribers:=2", "-p", f"pause_at:={SWITCH}",
                  "-p", f"initial_position:=[{', '.join(f'{v:.12f}' for v in start)}]"]
    logs = {name: tmp_path / f"{name}.log" for name in ("plant", "trajectory", "controller")}
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONTROLLER), "-p", "k1:=0.0"],
                     log=logs["controller"]), \
         NodeProcess("trajectory_ros", "trajectory_node",
                     ["--ros-args", "--params-file", str(TRAJECTORY)], log=logs["trajectory"]), \
         NodeProcess("plant_sim_ros", "plant_node", plant_args, log=logs["plant"]) as plant:
        client = AsyncParameterClient(ros, "controller")
        assert client.wait_for_services(60.0), logs["controller"].read_text()

        def now():
            return states[-1]["stamp"][0] if states else -1.0

        def set_(name, value):  # sent again if its answer is lost (parameter_calls.set_parameter)
            successful, reason = set_parameter(ros, client, name,
                                               Parameter(name, value=value).get_parameter_value(),
                                               60.0)
            return SetParametersResult(successful=successful, reason=reason)

        assert spin_until(ros, lambda: now() >= 1.0, 60.0), \
            "\n".join(log.read_text() for log in logs.values())
        for name, value, reason in [
            ("k1", 1000.0, "exceeds the sampled-data limit 1107 N m s/rad"),
            ("k", 5000.0, "k = 5000 1/s is beyond the sampled-data limit"),
            ("k1", -1.0, "out of range"),
            ("limit_action", "ignore", "not one of"),
        ]:
            result = set_(name, value)
            assert not result.successful and reason in result.reason, (name, result.reason)
        held = call_again(ros, lambda: client.get_parameters(["k1"]), 60.0, "get_parameters")
        assert held.values[0].double_value == 0.0        # the old value kept

        # the plant holds the state of SWITCH until k1 is set (pause_at): the first step with
        # k1 = 50 is SWITCH, on any machine
        resume = ros.create_client(Trigger, "/plant/resume")
        assert resume.wait_for_service(timeout_sec=60.0)
        paused = lambda: bool(status) and status[-1]["paused"][0] == 1.0  # noqa: E731
        assert spin_until(ros, lambda: paused() and now() >= SWITCH - 0.001 - 1e-9, 60.0), \
            logs["plant"].read_text()
        assert now() == pytest.approx(SWITCH - 0.001)  # the state of SWITCH held unpublished
        assert set_("k1", 50.0).successful
        answer = call_until_taken(ros, lambda: resume.call_async(Trigger.Request()),
                                  lambda: not paused(), 60.0, "resume")
        assert answer is None or answer.success, answer.message
        assert spin_until(ros, lambda: plant.proc.poll() is not None and now() >= END - 1e-9, 60.0)
    assert plant.proc.returncode == 0

    t = np.array([s["stamp"][0] for s in states])
    err = np.array([np.linalg.norm(s["position_error"]) for s in states])
    gain = np.array([s["gain"][0] for s in states])
    assert t[-1] == pytest.approx(END) and np.all(np.diff(t) > 0)
    switched = t[np.argmax(gain > 10.0 + 1e-9)]                    # first step with k1 = 50
    assert np.all(gain[t < switched] == 10.0) and switched == pytest.approx(SWITCH, abs=1e-9)
    before = np.sqrt(np.mean(err[(t >= 0.5) & (t < SWITCH)] ** 2))  # in-process: 7.1e-3 rad
    after = np.sqrt(np.mean(err[t >= SWITCH + 0.5] ** 2))           # 2.4e-3 rad
    assert after < 0.5 * before, (before, after)
    assert "gains k1 accepted" in logs["controller"].read_text()
