"""Plant node on the ROS graph (loopback-only namespace): lockstep timing, determinism,
malformed commands, realtime watchdog, parameter refusal."""
import subprocess
import time

import numpy as np
import pytest
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, topics
from msgs_schema.layouts import PLANT_STATUS_LAYOUT
from msgs_schema.parameter_calls import call_until_taken, set_parameter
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


WATCHDOG_TIMEOUT = 0.5
"""Large against the scheduling stalls of a shared 2-core VM (a 0.05 s timeout tripped while a
test was still commanding at 100 Hz)."""


@pytest.mark.parametrize("wait", ["timer", "spin"])
def test_realtime_watchdog_holds_the_safe_effort(ros, tmp_path, wait):
    """Realtime plant, commands stop: once their age passes command_timeout the plant applies
    the safe effort (zero, or the last one held) and keeps it, and reports the outage. Asserted
    on what the plant publishes: the effort field of its states and its /plant/status. Both
    ways of waiting for a tick (``realtime_wait``): an rclpy timer, and the polling loop, which
    must take the commands and serve the status timer between its polls."""
    for action in ("zero", "hold"):
        node = Commander(0, lambda m, k: [], f"rt_{action}_{wait}")
        node.received = []  # (wall time of receipt, effort[0], stamp in s) per state
        node.create_subscription(JointState, topics.JOINT_STATES, lambda m: node.received.append(
            (time.time(), m.effort[0], m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)),
            qos.LOOP)
        # T = 5 ms: a test node spinning one callback per call fell behind a 1 kHz stream of
        # states under load and never caught up with the status's stamp (60 s for 50 ms)
        args = ["--ros-args", "-p", "model:=tr_robot", "-p", "mode:=realtime",
                "-p", "control_period:=0.005", "-p", f"realtime_wait:={wait}",
                "-p", f"command_timeout:={WATCHDOG_TIMEOUT}", "-p", f"timeout_action:={action}"]
        log = tmp_path / f"plant_{action}_{wait}.log"
        with NodeProcess("plant_sim_ros", "plant_node", args, log=log) as plant:
            assert spin_until(node, lambda: node.pub.get_subscription_count() > 0
                              and node.status, 60), "plant not matched or no /plant/status"
            # a controller at about 100 Hz, each command a value of its own (3.0 + k 1e-3),
            # until the plant applies them; then one last command: a state carrying it was
            # published after the plant took it
            k, give_up = 0, time.monotonic() + 60
            while not any(e > 3.0 for _, e, _ in node.received[-20:]):
                k += 1
                node.pub.publish(Float64MultiArray(data=[3.0 + k * 1e-3, 0.0]))
                assert time.monotonic() < give_up and plant.proc.poll() is None, \
                    f"the plant applied no command within 60 s: {log.read_text()}"
                rclpy.spin_once(node, timeout_sec=0.01)
            # outages counted so far (at start-up before any command, and any stall of this
            # loaded test longer than the timeout): the one after the last command adds one
            counted = node.status[-1]["watchdog_timeouts"][0]
            last, t_last = 3.0 + (k + 1) * 1e-3, time.time()
            node.pub.publish(Float64MultiArray(data=[last, 0.0]))
            assert spin_until(node, lambda: any(e == last for _, e, _ in node.received), 60)
            i_last = min(i for i, (_, e, _) in enumerate(node.received) if e == last)
            t_sim = node.received[i_last][2]
            # the controller is gone: a status after the last command reports the outage, one
            # more than counted before it; then the states up to that status's stamp (another
            # topic: they may come later) and 50 more
            assert spin_until(node, lambda: node.status[-1]["stamp"][0] > t_sim
                              and node.status[-1]["watchdog_active"][0] == 1.0, 60), node.status[-1]
            assert node.status[-1]["watchdog_timeouts"][0] >= counted + 1, (counted, node.status[-1])
            t_status = node.status[-1]["stamp"][0]
            assert spin_until(node, lambda: node.received[-1][2] >= t_status + 0.05, 60)
        after = node.received[i_last:]  # from the first state of the last command on
        efforts = [e for _, e, _ in after]
        if action == "hold":
            assert all(e == last for e in efforts)  # the last command, held
        else:
            k_zero = efforts.index(0.0)
            assert all(e == last for e in efforts[:k_zero])
            assert all(e == 0.0 for e in efforts[k_zero:])  # stays
            # not before the timeout: published at least command_timeout after the plant took
            # the last command, which it took after the test sent it
            assert after[k_zero][0] >= t_last + WATCHDOG_TIMEOUT
        node.destroy_node()


def test_bad_parameters_refused_with_reason_old_value_kept(ros):
    node = Node("param_tester")
    with NodeProcess("plant_sim_ros", "plant_node", ["--ros-args", "-p", "model:=tr_robot"]):
        client = AsyncParameterClient(node, "plant")
        assert client.wait_for_services(timeout_sec=60)

        def set_params(param):  # sent again if its answer is lost (parameter_calls)
            ok, reason = set_parameter(node, client, param.name, param.to_parameter_msg().value, 60)
            return SetParametersResult(successful=ok, reason=reason)

        r = set_params(Parameter("command_timeout", Parameter.Type.DOUBLE, -1.0))
        assert not r.successful and "out of range" in r.reason  # rclpy checks the descriptor range
        r = set_params(Parameter("joint_damping", Parameter.Type.DOUBLE_ARRAY, [1.0]))
        assert not r.successful and "2 expected" in r.reason
        r = set_params(Parameter("timeout_action", Parameter.Type.STRING, "explode"))
        assert not r.successful and "not one of" in r.reason
        r = set_params(Parameter("model", Parameter.Type.STRING, "arm3"))
        assert not r.successful and "read-only" in r.reason
        r = set_params(Parameter("joint_damping", Parameter.Type.INTEGER_ARRAY, [0, 100]))
        assert r.successful  # integers accepted where doubles are declared
        r = set_params(Parameter("command_timeout", Parameter.Type.INTEGER, 2))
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
        # the plant exits once its readers have acknowledged every state: the last one is here
        # or on its way into this process
        assert spin_until(node, lambda: plant.proc.poll() is not None
                          and node.states and node.states[-1][0] == 250_000_000, 60)
    assert plant.proc.returncode == 0
    stamps = sorted({s[0] for s in node.states})
    assert stamps == [k * 1_000_000 for k in range(251)]
    node.destroy_node()


def test_start_gate_waits_for_the_named_node(ros, tmp_path):
    """wait_for_node: another subscriber (a user's echo tool, here a commander) reaching the
    count does not open the gate; the plant logs that it waits, publishes nothing, and the named
    node, subscribing later, gets every state from stamp 0 on."""
    from rclpy.executors import SingleThreadedExecutor
    early = Commander(10**6, pd_policy, "gate_early")
    log = tmp_path / "plant.log"
    args = ["--ros-args", "-p", "model:=tr_robot", "-p", "stop_after:=0.05",
            "-p", "wait_for_subscribers:=1", "-p", "wait_for_node:=/gate_recorder"]
    executor = SingleThreadedExecutor()
    executor.add_node(early)
    with NodeProcess("plant_sim_ros", "plant_node", args, log=log) as plant:
        assert spin_until(early, lambda: log.exists()
                          and "waiting for /gate_recorder's" in log.read_text(), 60,
                          executor), log.read_text() if log.exists() else "no plant log"
        assert early.states == []  # the gate held
        recorder = Node("gate_recorder")
        recorded = []
        recorder.create_subscription(JointState, topics.JOINT_STATES, lambda m: recorded.append(
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), qos.LOOP)
        executor.add_node(recorder)
        assert spin_until(early, lambda: plant.proc.poll() is not None
                          and recorded and recorded[-1] == 50_000_000, 60, executor), log.read_text()
    assert plant.proc.returncode == 0
    assert sorted(set(recorded)) == [k * 1_000_000 for k in range(51)]  # nothing missed
    assert min(s[0] for s in early.states) == 0
    executor.shutdown()
    recorder.destroy_node()
    early.destroy_node()


def test_pause_at_holds_the_state_until_resume(ros):
    """pause_at: the lockstep plant publishes nothing past the stamp before it (however long it
    waits), reports paused, refuses an earlier pause, and on ~/resume goes on to stop_after with
    every stamp once."""
    from std_srvs.srv import Trigger

    node = Commander(10**6, pd_policy, "pauser")
    args = ["--ros-args", "-p", "model:=tr_robot", "-p", "stop_after:=0.2",
            "-p", "wait_for_subscribers:=1", "-p", "pause_at:=0.1"]
    setter = AsyncParameterClient(node, "plant")
    resume = node.create_client(Trigger, "/plant/resume")
    with NodeProcess("plant_sim_ros", "plant_node", args) as plant:
        paused = lambda: node.status and node.status[-1]["paused"][0] == 1.0  # noqa: E731
        assert spin_until(node, paused, 60), "the plant did not report a pause"
        assert node.status[-1]["stamp"][0] == pytest.approx(0.1)
        n_status = len(node.status)
        assert spin_until(node, lambda: len(node.status) > n_status, 30)  # its next report
        assert node.status[-1]["paused"][0] == 1.0
        assert max(s[0] for s in node.states) == 99_000_000  # state 0.1 s held unpublished
        assert setter.wait_for_services(timeout_sec=60)
        successful, reason = set_parameter(  # sent again if its answer is lost (parameter_calls)
            node, setter, "pause_at",
            Parameter("pause_at", Parameter.Type.DOUBLE, 0.05).to_parameter_msg().value, 30)
        assert not successful and "already" in reason, reason
        answer = call_until_taken(node, lambda: resume.call_async(Trigger.Request()),
                                  lambda: not paused(), 30, "resume")  # (parameter_calls)
        assert answer is None or answer.success, answer.message
        assert spin_until(node, lambda: plant.proc.poll() is not None, 60)
    assert plant.proc.returncode == 0
    assert sorted({s[0] for s in node.states}) == [k * 1_000_000 for k in range(201)]
    node.destroy_node()


def test_pause_at_refused_in_realtime(ros):
    out = subprocess.run([str(executable("plant_sim_ros", "plant_node")), "--ros-args", "-p",
                          "model:=tr_robot", "-p", "mode:=realtime", "-p", "pause_at:=1.0"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "lockstep only" in out.stderr, out.stderr
