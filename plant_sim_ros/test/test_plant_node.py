"""Plant node on the ROS graph (loopback-only namespace): lockstep timing, determinism,
malformed commands, realtime watchdog, parameter refusal."""
import subprocess
import time

import numpy as np
import pytest
import rclpy
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, topics
from msgs_schema.layouts import PLANT_STATUS_LAYOUT
from msgs_schema.testing import NodeProcess, executable, spin_until, rclpy_for_module

pytestmark = pytest.mark.ros


ros = pytest.fixture(scope="module")(rclpy_for_module)


class Commander(Node):
    """Answers each new joint-state stamp with ``policy(msg)``, up to ``steps`` commands."""

    def __init__(self, steps, policy, name="commander"):
        super().__init__(name)
        self.steps, self.policy = steps, policy
        self.states, self.clock = [], []
        self.pub = self.create_publisher(Float64MultiArray, topics.EFFORT_COMMANDS, qos.LOOP)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_state, qos.LOOP)
        self.create_subscription(Clock, topics.CLOCK, lambda m: self.clock.append(
            m.clock.sec * 10**9 + m.clock.nanosec), qos.CLOCK)
        self.status = []
        self.create_subscription(Float64MultiArray, topics.PLANT_STATUS, lambda m: self.status.append(
            PLANT_STATUS_LAYOUT.decode(m)), qos.LOOP)
        self.answered = set()

    def _on_state(self, msg):
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        self.states.append((stamp, list(msg.position), list(msg.velocity), list(msg.effort)))
        if stamp in self.answered or len(self.answered) >= self.steps:
            return
        self.answered.add(stamp)
        for command in self.policy(msg, len(self.answered)):
            self.pub.publish(command)


def pd_policy(msg, k):
    q, dq = np.array(msg.position), np.array(msg.velocity)
    effort = -50.0 * (q - np.array([0.2, 0.8])) - 10.0 * dq
    return [Float64MultiArray(data=effort.tolist())]


def run_lockstep(name, steps, policy, extra=()):
    node = Commander(steps, policy, name)
    args = ["--ros-args", "-p", "model:=tr_robot", "-p", "initial_position:=[0.0, 0.5]", *extra]
    with NodeProcess("plant_sim_ros", "plant_node", args):
        assert spin_until(node, lambda: len(node.states) > steps, 60)
    node.destroy_node()
    return node


def test_lockstep_publishes_every_period_no_step_lost_or_doubled(ros):
    # the start gate, so that /clock 0 (sent once: re-announcements leave /clock alone) finds
    # the commander's subscription matched
    node = run_lockstep("lockstep_a", 1000, pd_policy, ("-p", "wait_for_subscribers:=1"))
    stamps = [s[0] for s in node.states]
    unique = sorted(set(stamps))
    # Re-announced states repeat a stamp; apart from those, stamps go up by exactly 1 ms.
    assert unique == [k * 1_000_000 for k in range(len(unique))]
    assert len(unique) == 1001
    assert all(b >= a for a, b in zip(stamps, stamps[1:]))
    assert set(node.clock) >= set(unique[:1000])
    # the loop converges to the PD set-point: the plant really integrates the commands
    assert node.states[-1][1] == pytest.approx([0.2, 0.8], abs=0.05)


def test_two_identical_runs_give_identical_states(ros):
    a = run_lockstep("lockstep_b", 300, pd_policy)
    b = run_lockstep("lockstep_c", 300, pd_policy)
    first = {s[0]: s[1:] for s in a.states}
    second = {s[0]: s[1:] for s in b.states}
    assert first.keys() == second.keys()
    assert all(first[k] == second[k] for k in first)


def test_malformed_commands_are_dropped_counted_and_the_loop_goes_on(ros):
    bad = [
        Float64MultiArray(data=[1.0]),
        Float64MultiArray(data=[]),
        Float64MultiArray(data=[float("nan"), 0.0]),
        Float64MultiArray(data=[float("inf"), 0.0]),
        Float64MultiArray(data=[0.0, 0.0, 0.0]),
    ]

    def policy(msg, k):
        return bad + pd_policy(msg, k)  # the malformed ones first, then the real command

    node = run_lockstep("lockstep_d", 200, policy)
    stamps = sorted({s[0] for s in node.states})
    assert stamps == [k * 1_000_000 for k in range(201)]
    # the status topic (1 Hz) reports 5 drops per answered state
    node2 = Commander(0, policy, "status_reader")
    with NodeProcess("plant_sim_ros", "plant_node", ["--ros-args", "-p", "model:=tr_robot"]):
        pub = node2.pub
        assert spin_until(node2, lambda: pub.get_subscription_count() > 0, 20)
        for m in bad * 20:  # paced, well within the loop QoS depth
            pub.publish(m)
            rclpy.spin_once(node2, timeout_sec=0.005)
        assert spin_until(node2, lambda: node2.status and node2.status[-1]["dropped_commands"][0] == 100, 20)
    assert node2.status[-1]["steps"][0] == 0
    node2.destroy_node()


def test_realtime_watchdog_holds_the_safe_effort(ros):
    for action, expected in (("zero", 0.0), ("hold", 3.0)):
        node = Commander(0, lambda m, k: [], f"rt_{action}")
        args = ["--ros-args", "-p", "model:=tr_robot", "-p", "mode:=realtime",
                "-p", "command_timeout:=0.05", "-p", f"timeout_action:={action}"]
        with NodeProcess("plant_sim_ros", "plant_node", args):
            assert spin_until(node, lambda: node.pub.get_subscription_count() > 0, 20)
            t_end = time.monotonic() + 0.5
            while time.monotonic() < t_end:  # a controller at about 100 Hz
                node.pub.publish(Float64MultiArray(data=[3.0, 0.0]))
                rclpy.spin_once(node, timeout_sec=0.01)
            n_before = len(node.states)
            assert node.states[-1][3][0] == 3.0
            spin_until(node, lambda: False, 0.5)  # the controller is gone
        efforts = [s[3][0] for s in node.states[n_before:]]
        assert len(efforts) > 100  # the plant keeps stepping in real time
        # within the timeout (+ a few periods) the safe effort is applied, and stays
        tail = efforts[len(efforts) // 2:]
        assert all(e == expected for e in tail)
        node.destroy_node()


def test_bad_parameters_refused_with_reason_old_value_kept(ros):
    node = Node("param_tester")
    with NodeProcess("plant_sim_ros", "plant_node", ["--ros-args", "-p", "model:=tr_robot"]):
        client = node.create_client(SetParameters, "/plant/set_parameters")
        assert client.wait_for_service(timeout_sec=20)

        def set_params(*params):
            req = SetParameters.Request(parameters=[p.to_parameter_msg() for p in params])
            future = client.call_async(req)
            rclpy.spin_until_future_complete(node, future, timeout_sec=10)
            return [r for r in future.result().results]

        (r,) = set_params(Parameter("command_timeout", Parameter.Type.DOUBLE, -1.0))
        assert not r.successful and "out of range" in r.reason  # rclpy checks the descriptor range
        (r,) = set_params(Parameter("joint_damping", Parameter.Type.DOUBLE_ARRAY, [1.0]))
        assert not r.successful and "2 expected" in r.reason
        (r,) = set_params(Parameter("timeout_action", Parameter.Type.STRING, "explode"))
        assert not r.successful and "not one of" in r.reason
        (r,) = set_params(Parameter("model", Parameter.Type.STRING, "arm3"))
        assert not r.successful and "read-only" in r.reason
        (r,) = set_params(Parameter("joint_damping", Parameter.Type.INTEGER_ARRAY, [0, 100]))
        assert r.successful  # integers accepted where doubles are declared
        (r,) = set_params(Parameter("command_timeout", Parameter.Type.INTEGER, 2))
        assert r.successful
    node.destroy_node()


def test_bad_start_up_value_refused_with_reason(ros):
    exe = executable("plant_sim_ros", "plant_node")
    out = subprocess.run([str(exe), "--ros-args", "-p", "model:=tr_robot", "-p",
                          "effort_limit:=[1.0, -5.0]"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    assert "below the minimum" in out.stderr or "out of range" in out.stderr
    out = subprocess.run([str(exe), "--ros-args", "-p", "model:=nowhere"], capture_output=True,
                         text=True, timeout=30)
    assert out.returncode == 2 and "neither one of" in out.stderr


def test_start_gate_and_stop_after(ros):
    """With wait_for_subscribers the first state goes out only once the subscriber is there;
    with stop_after the plant publishes exactly the states up to that sim time, then exits 0."""
    node = Commander(10**6, pd_policy, "gated")
    args = ["--ros-args", "-p", "model:=tr_robot", "-p", "stop_after:=0.25",
            "-p", "wait_for_subscribers:=1"]
    with NodeProcess("plant_sim_ros", "plant_node", args) as plant:
        assert spin_until(node, lambda: plant.proc.poll() is not None, 60)
        spin_until(node, lambda: False, 0.3)
    assert plant.proc.returncode == 0
    stamps = sorted({s[0] for s in node.states})
    assert stamps == [k * 1_000_000 for k in range(251)]
    node.destroy_node()
