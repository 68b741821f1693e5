"""msgs_schema.intra_process: the copies a subscription gets, the participant profile that keeps
Fast DDS from delivering a second time (and that Fast DDS honours it), the QoS rule and the
refusal of another middleware. The container's deliveries in a running graph are checked by
tests/test_experiment_e2e.py (bit for bit against separate processes, each message once)."""
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from msgs_schema.intra_process import (IGNORE_LOCAL_ENDPOINTS, _compatible, check_middleware,
                                       copy_message, participant_profile)
from msgs_schema.testing import require_isolated_network

ROOT = Path(__file__).resolve().parents[2]
OUR_PROFILE = ROOT / "msgs_schema" / "config" / "fastdds_discovery.xml"
NS = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def joint_state() -> JointState:
    msg = JointState(name=[f"j{i}" for i in range(6)], position=[0.1 * i for i in range(6)],
                     velocity=[0.2] * 6, effort=[0.3] * 6)
    msg.header.stamp.sec, msg.header.frame_id = 3, "base"
    return msg


def labelled_array() -> Float64MultiArray:
    msg = Float64MultiArray(data=[float(i) for i in range(12)])
    msg.layout.dim = [MultiArrayDimension(label=label, size=6, stride=12 - 6 * k)
                      for k, label in enumerate(("position", "velocity"))]
    return msg


@pytest.mark.parametrize("make", [joint_state, labelled_array,
                                  lambda: Clock(clock=joint_state().header.stamp),
                                  lambda: Imu(orientation_covariance=np.arange(9.0))])
def test_a_copy_equals_the_message_and_shares_nothing_it_could_change(make):
    msg = make()
    copy = copy_message(msg)
    assert copy == msg and copy is not msg
    for other in (copy, msg):  # changing either leaves the other as it was
        twin = copy_message(other)
        if isinstance(other, JointState):
            other.header.stamp.sec = 99
            other.position[0] = 9.0
            other.name[0] = "changed"
        elif isinstance(other, Float64MultiArray):
            other.layout.dim[0].label = "changed"
            other.data[0] = 9.0
        elif isinstance(other, Clock):
            other.clock.nanosec = 7
        else:
            other.orientation_covariance[0] = 9.0
            other.orientation.x = 9.0
        assert twin != other and twin == make()


def profile_property(xml: str):
    root = ET.fromstring(xml)
    found = [p for p in root.iter(f"{{{NS['dds']}}}property")
             if p.findtext("dds:name", namespaces=NS) == IGNORE_LOCAL_ENDPOINTS]
    return root, found


def test_the_profile_keeps_the_users_settings_and_adds_the_property_once(tmp_path):
    root, found = profile_property(participant_profile(OUR_PROFILE))
    assert len(found) == 1 and found[0].findtext("dds:value", namespaces=NS) == "true"
    # the announcement period of the project's profile is still there, in the same profile
    default = root.find(".//dds:participant[@is_default_profile='true']", NS)
    assert default.get("profile_name") == "adaptive_control_ros_participant"
    assert default.find(".//dds:leaseAnnouncement/dds:nanosec", NS).text == "500000000"
    assert found[0] in list(default.iter())
    # no profile file: one default participant profile with the property
    root, found = profile_property(participant_profile(None))
    assert len(found) == 1 and len(root.findall(".//dds:participant", NS)) == 1
    # a profile that has the property already (set false) and no default participant
    again = tmp_path / "again.xml"
    again.write_text(participant_profile(OUR_PROFILE).replace(">true<", ">false<"))
    _, found = profile_property(participant_profile(again))
    assert [p.findtext("dds:value", namespaces=NS) for p in found] == ["true"]
    other = tmp_path / "other.xml"
    other.write_text(f'<profiles xmlns="{NS["dds"]}"><participant profile_name="mine">'
                     "<rtps/></participant></profiles>")
    root, found = profile_property(participant_profile(other))
    assert len(found) == 1 and len(root.findall("dds:participant", NS)) == 2
    assert "ns0:" not in participant_profile(other)  # Fast DDS reads unprefixed names only


def test_qos_rule_is_ddss_request_offered_rule():
    def qos(reliability, durability=DurabilityPolicy.VOLATILE):
        return QoSProfile(depth=1, reliability=reliability, durability=durability)
    reliable, best_effort = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
    assert _compatible(qos(reliable), qos(best_effort))
    assert not _compatible(qos(best_effort), qos(reliable))
    assert _compatible(qos(reliable, DurabilityPolicy.TRANSIENT_LOCAL), qos(reliable))
    assert not _compatible(qos(reliable), qos(reliable, DurabilityPolicy.TRANSIENT_LOCAL))


def test_another_middleware_is_refused_with_the_reason():
    check_middleware("rmw_fastrtps_cpp")
    with pytest.raises(ValueError, match="needs rmw_fastrtps_cpp .* runs rmw_cyclonedds_cpp"):
        check_middleware("rmw_cyclonedds_cpp")


PUBLISHER = """
import json, sys, tempfile
from pathlib import Path
if sys.argv[1] == "ignore":
    from msgs_schema.intra_process import use_participant_profile
    use_participant_profile(Path(tempfile.mkdtemp()))
import rclpy
from rclpy.duration import Duration
from std_msgs.msg import Float64MultiArray
from msgs_schema import qos
rclpy.init()
node = rclpy.create_node("ipc_probe_pub")
local = []
topic = sys.argv[2]
node.create_subscription(Float64MultiArray, topic, local.append, qos.LOOP)
pub = node.create_publisher(Float64MultiArray, topic, qos.LOOP)
# the other process's reader matched (and, without the property, the local one too); the
# graph has both readers either way
wanted = 1 if sys.argv[1] == "ignore" else 2
while pub.get_subscription_count() < wanted or node.count_subscribers(topic) < 2:
    rclpy.spin_once(node, timeout_sec=0.05)
matched = pub.get_subscription_count()
for i in range(5):
    pub.publish(Float64MultiArray(data=[float(i)]))
assert pub.wait_for_all_acked(Duration(seconds=60))  # every matched reader has all five
for _ in range(10):
    rclpy.spin_once(node, timeout_sec=0.0)  # what reached the local reader is taken
print(json.dumps({"matched": matched, "local": len(local)}))
node.destroy_node()
rclpy.shutdown()
"""
READER = """
import sys
import rclpy
from std_msgs.msg import Float64MultiArray
from msgs_schema import qos
rclpy.init()
node = rclpy.create_node("ipc_probe_sub")
got = []
node.create_subscription(Float64MultiArray, sys.argv[1], got.append, qos.LOOP)
while len(got) < 5:
    rclpy.spin_once(node, timeout_sec=0.05)
print(len(got))
node.destroy_node()
rclpy.shutdown()
"""


@pytest.mark.ros
@pytest.mark.parametrize("mode", ["ignore", "deliver"])
def test_fast_dds_honours_the_profile_a_local_reader_gets_nothing(mode, tmp_path):
    """With the container's profile, the middleware delivers nothing to a reader of the same
    process (the container delivers it) and everything to one in another process; without
    it, both get every message. A topic of each case's own: no reader of the other case can
    match."""
    require_isolated_network()
    topic = f"/ipc_probe_{mode}"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    reader = subprocess.Popen([sys.executable, "-c", READER, topic], env=env,
                              stdout=subprocess.PIPE, text=True)
    try:
        done = subprocess.run([sys.executable, "-c", PUBLISHER, mode, topic], env=env,
                              capture_output=True, text=True, timeout=180)
        assert done.returncode == 0, done.stderr
        assert reader.wait(timeout=60) == 0 and reader.stdout.read().strip() == "5"
    finally:
        reader.kill()
    result = json.loads(done.stdout.strip().splitlines()[-1])
    if mode == "ignore":
        assert result == {"matched": 1, "local": 0}
    else:
        assert result == {"matched": 2, "local": 5}


class FakePublisher:
    """What IntraProcess uses of an rclpy Publisher; ``external`` readers matched by DDS."""

    def __init__(self, topic, msg_type, qos_profile, external=0):
        self.topic_name, self.msg_type, self.qos_profile = topic, msg_type, qos_profile
        self.external, self.sent = external, []

    def publish(self, msg):
        self.sent.append(msg)

    def get_subscription_count(self):
        return self.external


class FakeSubscription:
    def __init__(self, topic, msg_type, qos_profile, raw=False):
        from rclpy.subscription import Subscription
        self.topic_name, self.msg_type, self.qos_profile = topic, msg_type, qos_profile
        self.raw = raw
        self._callback_type = Subscription.CallbackType.MessageOnly
        self.got = []
        self.callback = self.got.append

    def get_publisher_count(self):
        return 0


class FakeNode:
    def __init__(self, publishers=(), subscriptions=()):
        self._publishers, self._subscriptions = list(publishers), list(subscriptions)

    @property
    def publishers(self):
        yield from self._publishers

    @property
    def subscriptions(self):
        yield from self._subscriptions


RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_deliveries_go_to_compatible_local_readers_and_to_dds_only_when_it_has_readers():
    from msgs_schema.intra_process import IntraProcess
    from rclpy.serialization import deserialize_message

    states = FakePublisher("/joint_states", JointState, RELIABLE)
    noisy = FakePublisher("/joint_states", JointState, BEST_EFFORT)
    latched = FakePublisher("/description", Float64MultiArray, LATCHED)
    reader = FakeSubscription("/joint_states", JointState, RELIABLE)
    lossy = FakeSubscription("/joint_states", JointState, BEST_EFFORT)
    raw = FakeSubscription("/joint_states", JointState, BEST_EFFORT, raw=True)
    other_type = FakeSubscription("/joint_states", Float64MultiArray, RELIABLE)
    nodes = [FakeNode([states, noisy, latched]), FakeNode([], [reader, lossy, raw, other_type])]
    ipc = IntraProcess(nodes)
    # the count a node sees: its local readers of a compatible QoS and type, and DDS's
    assert states.get_subscription_count() == 3 and noisy.get_subscription_count() == 2
    assert reader.get_publisher_count() == 1 and lossy.get_publisher_count() == 2
    msg = joint_state()
    states.publish(msg)
    noisy.publish(msg)
    latched.publish(labelled_array())
    assert states.sent == [] and noisy.sent == []  # no reader in another process: DDS left out
    assert latched.sent == [labelled_array()]      # transient local: kept for late joiners
    msg.header.stamp.sec = 42                       # the publisher reuses its message
    while ipc.queue:
        ipc.deliver()
    assert reader.got == [joint_state()]
    assert lossy.got == [joint_state(), joint_state()]
    assert [deserialize_message(b, JointState) for b in raw.got] == lossy.got
    assert other_type.got == []
    assert reader.got[0] is not lossy.got[0]        # each its own copy
    assert ipc.summary() == "intra-process deliveries: /joint_states 5"
    # a reader in another process: DDS gets the message too; a local reader made later is served
    states.external = 1
    late = FakeSubscription("/joint_states", JointState, RELIABLE)
    nodes[1]._subscriptions.append(late)
    states.publish(msg)
    while ipc.queue:
        ipc.deliver()
    assert states.sent == [msg] and late.got == [msg] and reader.got[-1] == msg
    assert states.get_subscription_count() == 5
    with pytest.raises(TypeError, match="Expected .*JointState"):  # refused, as rclpy refuses it
        states.publish(labelled_array())
    assert not ipc.queue and len(states.sent) == 1


def test_a_delivery_chain_yields_to_the_executor_after_its_slice(monkeypatch):
    """A lockstep cycle publishes from its callbacks: ``deliver`` runs what they queue, but
    returns after DELIVER_SLICE_S with the rest still queued, so timers and services run."""
    from msgs_schema import intra_process

    ping = FakePublisher("/ping", Float64MultiArray, RELIABLE)
    echo = FakeSubscription("/ping", Float64MultiArray, RELIABLE)
    ipc = intra_process.IntraProcess([FakeNode([ping], [echo])])
    echo.callback = lambda m: (echo.got.append(m), ping.publish(m))  # answers forever
    clock = iter(np.arange(0.0, 1.0, 0.001))
    monkeypatch.setattr(intra_process.time, "monotonic", lambda: next(clock))
    ping.publish(labelled_array())
    ipc.deliver()
    assert len(echo.got) == int(intra_process.DELIVER_SLICE_S / 0.001) + 1
    assert len(ipc.queue) == 1
