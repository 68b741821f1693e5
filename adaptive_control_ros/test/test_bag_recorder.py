"""bag_recorder in the ROS graph: what a test node publishes comes back from the bag byte for byte
(through bag_reader, the mcap reader and the rosbags reader), counts and metadata.yaml match,
SIGINT and SIGTERM finalise the bag, a discovered topic and a burst are recorded whole, and an
existing bag is never overwritten.

The test node publishes the CDR of rclpy.serialization.serialize_message: Fast CDR leaves the
alignment padding of that buffer uninitialised, so only the bytes actually sent can be compared
byte for byte with the bag.
"""
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from msgs_schema import rclpy_compat, topics
from msgs_schema.testing import NodeProcess, executable, require_isolated_network, spin_until

pytestmark = pytest.mark.ros
N = 300
MATCH_TIMEOUT = 60.0


@pytest.fixture(scope="module")
def node():
    require_isolated_network()
    import rclpy

    rclpy.init()
    test_node = rclpy.create_node("bag_test_publisher")
    yield test_node
    test_node.destroy_node()
    rclpy.try_shutdown()


def acknowledged(publishers, seconds: float = MATCH_TIMEOUT) -> None:
    """Wait until every matched reader has acknowledged all each publisher sent (an upper
    bound, not a window)."""
    from rclpy.duration import Duration

    for publisher in publishers:
        assert publisher.wait_for_all_acked(Duration(seconds=seconds)), publisher.topic_name


def recorder(output, log, *params):
    args = ["--ros-args", "-p", f"output:={output}"]
    for p in params:
        args += ["-p", p]
    return NodeProcess("adaptive_control_ros", "bag_recorder", args, log=log)


def messages(k):
    """The messages of lockstep step k: state, reference, controller state, effort command."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from msgs_schema.layouts import controller_state_layout, reference_layout

    t = k * 1e-3
    js = JointState(name=["x", "phi"], position=[np.sin(t), k * 0.5], velocity=[np.cos(t), 0.5],
                    effort=[1.0 + k, -2.0])
    js.header.stamp.sec, js.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
    ref = reference_layout(2).encode(
        {"stamp": t, "position": [np.sin(t), 0.0], "velocity": [1.0, 2.0], "acceleration": [0, k]})
    state = controller_state_layout(2, n_parameters=3).encode({
        "stamp": t, "position_error": [1e-3 * k, 0], "velocity_error": [0, 0],
        "sliding_variable": [0, 1], "effort": [1.0, 2.0], "parameter_estimate": [3, 2, 2 + t],
        "gain": [], "gain_matrix_norm": [], "prediction_error": []})
    effort = Float64MultiArray(data=[float(k), -float(k)])
    return {topics.JOINT_STATES: js, topics.REFERENCE: ref, topics.CONTROLLER_STATE: state,
            topics.EFFORT_COMMANDS: effort}


def mcap_messages(bag_dir):
    from mcap.reader import make_reader

    (mcap_file,) = Path(bag_dir).glob("*.mcap")
    out = {}
    with open(mcap_file, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
            out.setdefault(channel.topic, []).append((message.log_time, message.data))
    return out


def test_lockstep_topics_recorded_byte_for_byte_and_sigint_finalises(node, tmp_path):
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message
    from rosbags.interfaces import QosReliability
    from rosbags.rosbag2 import Reader
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from msgs_schema.qos import LOOP
    from adaptive_control_ros.recording.bag_reader import read_bag, seconds_array_ns

    bag_dir = tmp_path / "run"
    types = {topics.JOINT_STATES: JointState, topics.REFERENCE: Float64MultiArray,
             topics.CONTROLLER_STATE: Float64MultiArray, topics.EFFORT_COMMANDS: Float64MultiArray}
    pubs = {name: node.create_publisher(kind, name, LOOP) for name, kind in types.items()}
    node.declare_parameter("kd", 100.0)
    sent = {name: [] for name in pubs}
    log = tmp_path / "recorder.log"
    with recorder(bag_dir, log, f"expect_publishers:={','.join(pubs)}") as rec:
        # Both ends matched: each publisher counts the recorder's subscription, and the
        # recorder's readers count a publisher (its 'publishers matched' line: a volatile
        # reader drops what a writer sent before the reader matched it; the first 1 to 14
        # steps were lost in 4 of 26 runs with the writer's count alone)
        assert spin_until(node, lambda: all(p.get_subscription_count() for p in pubs.values())
                          and any(i.node_name == "bag_recorder" for i in
                                  node.get_subscriptions_info_by_topic("/parameter_events"))
                          and "publishers matched" in log.read_text(), MATCH_TIMEOUT), \
            log.read_text()
        t_start = time.time_ns()
        for k in range(N):
            if k == N // 2:
                # the change reaches the recorder after state N/2 - 1 and before state N/2:
                # both acknowledged by its readers (a reliable writer resends what a busy
                # reader's transport dropped, and the resent sample is received, so dated, late:
                # 73 steps late once, on a loaded machine, with no wait here)
                acknowledged(pubs.values())
                node.set_parameters([Parameter("kd", value=50.0)])
                acknowledged([rclpy_compat.parameter_event_publisher(node)])
            for name, msg in messages(k).items():
                data = serialize_message(msg)
                pubs[name].publish(data)
                sent[name].append(data)
            time.sleep(2e-4)  # a fast lockstep period
        acknowledged(pubs.values())
        t_end = time.time_ns()
        assert rec.stop() == 0

    log = (tmp_path / "recorder.log").read_text()
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 8 and meta["storage_identifier"] == "mcap", log
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    recorded = mcap_messages(bag_dir)
    for name in pubs:
        missing = [k for k, data in enumerate(sent[name]) if data not in {d for _, d in recorded[name]}]
        assert counts[name] == N, f"{name}: steps {missing} not recorded"
    assert counts[topics.CLOCK] == 0 and counts[topics.OBSERVER_JOINT_STATES] == 0
    assert meta["message_count"] == sum(counts.values())
    hashes = {t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
              for t in meta["topics_with_message_count"]}
    for name in pubs:
        (info,) = [i for i in node.get_publishers_info_by_topic(name)
                   if i.node_name == "bag_test_publisher"]
        assert hashes[name] == str(info.topic_type_hash)

    for name in pubs:
        assert [data for _, data in recorded[name]] == sent[name]
        log_times = [t for t, _ in recorded[name]]
        assert log_times == sorted(log_times) and t_start <= log_times[0] <= log_times[-1] <= t_end

    with Reader(bag_dir) as reader:
        assert reader.message_count == meta["message_count"]
        assert {c.topic: c.msgcount for c in reader.connections}[topics.JOINT_STATES] == N
        conn = next(c for c in reader.connections if c.topic == topics.JOINT_STATES)
        assert conn.ext.offered_qos_profiles[0].reliability == QosReliability.RELIABLE

    bag = read_bag(bag_dir)
    js = bag.joint_states()
    expected = [messages(k) for k in range(N)]
    assert js.names == ("x", "phi") and js.dropped == 0
    np.testing.assert_array_equal(js.position, [m[topics.JOINT_STATES].position for m in expected])
    np.testing.assert_array_equal(seconds_array_ns(js.t), np.arange(N) * 1_000_000)
    ref = bag.arrays(topics.REFERENCE)
    np.testing.assert_array_equal(ref.fields["acceleration"][:, 1], np.arange(N))
    state = bag.arrays(topics.CONTROLLER_STATE)
    np.testing.assert_array_equal(state.fields["parameter_estimate"][:, 2], 2 + np.arange(N) * 1e-3)
    effort = bag.arrays(topics.EFFORT_COMMANDS)
    np.testing.assert_array_equal(effort.fields["data"][:, 0], np.arange(N))
    changes = [e for e in bag.parameter_events()
               if e.node == "/bag_test_publisher" and e.kind == "changed"]
    assert [(e.name, e.value) for e in changes] == [("kd", 50.0)]
    # received after state N/2 - 1 and before state N/2
    assert changes[0].time == pytest.approx((N // 2 - 1) * 1e-3)
    for p in pubs.values():
        node.destroy_publisher(p)


def test_discovered_topic_burst_and_sigterm(node, tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray

    bag_dir = tmp_path / "burst"
    pub = node.create_publisher(
        Float64MultiArray, "/burst", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    log = tmp_path / "recorder.log"
    with recorder(bag_dir, log, "topics:=['/burst', '/joint_states']",
                  "expect_publishers:=/burst") as rec:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0
                          and "publishers matched" in log.read_text(), MATCH_TIMEOUT), log.read_text()
        sent = [serialize_message(Float64MultiArray(data=[float(k)] * 5)) for k in range(1000)]
        for data in sent:  # as fast as rclpy publishes: the recorder's depth-1000 queue holds them
            pub.publish(data)
        # every sample in the recorder's reader before the SIGTERM (a loaded machine took more
        # than 10 s to acknowledge the 1000 once)
        acknowledged([pub])
        rec.proc.terminate()
        assert rec.proc.wait(MATCH_TIMEOUT) == 0, log.read_text()
    recorded = mcap_messages(bag_dir)
    assert [data for _, data in recorded["/burst"]] == sent
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts == {"/burst": 1000, "/joint_states": 0}
    node.destroy_publisher(pub)


def test_refuses_to_overwrite_an_existing_bag(node, tmp_path):
    existing = tmp_path / "old_bag"
    existing.mkdir()
    (existing / "metadata.yaml").write_text("keep me\n")
    out = subprocess.run(
        [str(executable("adaptive_control_ros", "bag_recorder")),
         "--ros-args", "-p", f"output:={existing}"],
        capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert f"output {existing} exists already: not overwriting a bag" in out.stderr + out.stdout
    assert sorted(p.name for p in existing.iterdir()) == ["metadata.yaml"]
    assert (existing / "metadata.yaml").read_text() == "keep me\n"


def test_joint_states_held_until_the_expected_nodes_parameters_are_recorded(node, tmp_path):
    """With expect_parameters the recorder subscribes /joint_states only once every named
    node's parameters are in the bag: a plant gated on the recorder's subscription
    (wait_for_node:=/bag_recorder) starts after them, and the bag holds the settings first."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from msgs_schema.qos import LOOP
    from adaptive_control_ros.recording.bag_reader import read_bag

    bag_dir = tmp_path / "held"
    log = tmp_path / "recorder.log"
    state_pub = node.create_publisher(JointState, topics.JOINT_STATES, LOOP)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    late = None
    try:
        with recorder(bag_dir, log, "expect_parameters:=/late_node,bag_test_publisher") as rec:
            # the recorder is up and has recorded the parameters of the node that exists ...
            assert spin_until(node, lambda: "parameters of /bag_test_publisher recorded"
                              in log.read_text(), MATCH_TIMEOUT, executor), log.read_text()
            # ... and still holds /joint_states: /late_node is not there yet
            assert "ready:" not in log.read_text() and state_pub.get_subscription_count() == 0
            late = rclpy.create_node("late_node")
            late.declare_parameter("gain", 7.5)
            executor.add_node(late)
            assert spin_until(node, lambda: "ready: parameters of /late_node, /bag_test_publisher"
                              " recorded; recording /joint_states" in log.read_text()
                              and state_pub.get_subscription_count() > 0, MATCH_TIMEOUT,
                              executor), log.read_text()
            # both ends matched: the recorder's new reader counts this publisher
            assert spin_until(node, lambda: "publishers matched on /joint_states"
                              in log.read_text(), MATCH_TIMEOUT, executor), log.read_text()
            sent = [serialize_message(messages(k)[topics.JOINT_STATES]) for k in range(20)]
            for data in sent:
                state_pub.publish(data)
            acknowledged([state_pub])
            assert rec.stop() == 0
    finally:
        if late is not None:
            executor.remove_node(late)
            late.destroy_node()
        executor.remove_node(node)
        node.destroy_publisher(state_pub)
    recorded = mcap_messages(bag_dir)
    assert [data for _, data in recorded[topics.JOINT_STATES]] == sent
    bag = read_bag(bag_dir)
    gain = [e for e in bag.parameter_events() if e.node == "/late_node" and e.name == "gain"]
    assert gain and {e.value for e in gain} == {7.5}  # declared (if matched by then), snapshot
    first_state_ns = min(t for t, _ in recorded[topics.JOINT_STATES])
    snapshots = [t for t, data in recorded[topics.PARAMETER_EVENTS]]
    assert len(snapshots) >= 2 and max(snapshots) < first_state_ns


@pytest.mark.parametrize("params, reason", [
    (["expect_parameters:=/plant", "topics:=['/joint_states']"],
     "expect_parameters needs /parameter_events among the topics"),
    (["expect_parameters:=/plant", "expect_publishers:=/reference,/joint_states"],
     "expect_publishers: /joint_states is subscribed only after expect_parameters"),
])
def test_refuses_expectations_it_could_never_meet(params, reason, tmp_path):
    args = ["--ros-args", "-p", f"output:={tmp_path / 'bag'}"]
    for p in params:
        args += ["-p", p]
    out = subprocess.run([str(executable("adaptive_control_ros", "bag_recorder")), *args],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and reason in out.stderr, out.stderr + out.stdout
    assert not (tmp_path / "bag").exists()
