"""controller_node on the ROS graph (loopback-only namespace): lockstep with the plant node,
the command of every stamp equal to the core law's, gains through the standard set_parameters
service, malformed input dropped, re-announced stamps, plant reset."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from adaptive_control_ros.adaptive import ADAPTIVE_LAWS
from adaptive_control_ros.controller_node import make_gains
from adaptive_control_ros.robot_model import RobotModel
from msgs_schema import qos, topics
from msgs_schema.layouts import Encoder, Layout, controller_state_layout, reference_layout, stamp_seconds
from msgs_schema.testing import NodeProcess, spin_until, rclpy_for_module
from trajectory_ros.generators import make_trajectory

pytestmark = pytest.mark.ros

CONFIG = Path(__file__).resolve().parents[1] / "config"
PLANT_CONFIG = Path(__file__).resolve().parents[2] / "plant_sim_ros" / "config" / "tr_robot.yaml"
STATE_LAYOUT = controller_state_layout(2, 3, 0, with_estimator=True)


ros = pytest.fixture(scope="module")(rclpy_for_module)


def replica(config: str):
    """The core law the node runs, from the same parameter file."""
    values = yaml.safe_load((CONFIG / config).read_text())["/**"]["ros__parameters"]
    law_type, gains_type = ADAPTIVE_LAWS[values["controller"]]
    defaults = {f: getattr(gains_type(), f) for f in gains_type.__dataclass_fields__}
    gains = {**defaults, **{k: v for k, v in values.items() if k in defaults}}
    return law_type(RobotModel(values["model"]), make_gains(gains_type, gains), 1e-3), gains, gains_type


class Harness(Node):
    """Trajectory side of the loop: one reference per new state stamp (unless held), and a
    recorder of states, commands and controller states."""

    def __init__(self, name: str, answer_states: bool = True):
        super().__init__(name)
        self.reference = make_trajectory("tr_circle", "tr_robot")
        self.encoder = Encoder(reference_layout(2))
        self.answer_states = answer_states
        self.states, self.references, self.commands, self.controller = {}, {}, [], []
        self.hold_at: set[int] = set()
        self.held: list[float] = []
        self.joint_pub = self.create_publisher(JointState, topics.JOINT_STATES, qos.LOOP)
        self.ref_pub = self.create_publisher(Float64MultiArray, topics.REFERENCE, qos.LOOP)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_state, qos.LOOP)
        self.create_subscription(Float64MultiArray, topics.EFFORT_COMMANDS,
                                 lambda m: self.commands.append(list(m.data)), qos.LOOP)
        self.create_subscription(Float64MultiArray, topics.CONTROLLER_STATE,
                                 lambda m: self.controller.append(STATE_LAYOUT.decode(m)), qos.LOOP)
        self.client = self.create_client(SetParameters, "/controller/set_parameters")

    def _on_state(self, msg: JointState) -> None:
        stamp = stamp_seconds(msg.header.stamp)
        if not self.answer_states or stamp in self.states:
            return
        idx = [list(msg.name).index(j) for j in ("x", "phi")]
        self.states[stamp] = tuple(np.asarray(f)[idx] for f in (msg.position, msg.velocity, msg.effort))
        if len(self.states) - 1 in self.hold_at:
            self.held.append(stamp)
        else:
            self.publish_reference(stamp)

    def wait_for_controller(self) -> None:
        """Until the controller subscribes and publishes, then 1 s for discovery to settle."""
        assert spin_until(self, lambda: self.joint_pub.get_subscription_count() > 0
                          and self.ref_pub.get_subscription_count() > 0
                          and self.count_publishers(topics.CONTROLLER_STATE) > 0, 30)
        spin_until(self, lambda: False, 1.0)

    def publish_reference(self, stamp: float) -> None:
        q, dq, ddq = self.reference(stamp)
        self.references[stamp] = (q, dq, ddq)
        self.ref_pub.publish(self.encoder.encode({"stamp": stamp, "position": q, "velocity": dq,
                                                  "acceleration": ddq}))

    def set_parameters(self, **values):
        assert self.client.wait_for_service(timeout_sec=20.0)
        request = SetParameters.Request(parameters=[
            Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        future = self.client.call_async(request)
        assert spin_until(self, future.done, 20.0)
        return future.result().results[0]

    def answered(self) -> dict[float, np.ndarray]:
        """Effort of each answered stamp (from /controller/state, which carries the stamp)."""
        out = {}
        for state in self.controller:
            stamp = float(state["stamp"][0])
            assert stamp not in out, f"two controller states for stamp {stamp}"
            out[stamp] = state["effort"]
        return out


def test_lockstep_with_the_plant_and_gains_through_set_parameters(ros, tmp_path):
    """200 periods of composite control with plant_node: one controller state per stamp, each
    command equal (to 1e-12) to the core law fed the same messages. KD set through
    set_parameters while a reference is held changes that very command by -dKD s; a negative
    KD and a wrong length are refused with their reasons and the loop goes on unchanged."""
    node = Harness("harness_a")
    node.hold_at = {100, 120}
    steps = 200
    controller = NodeProcess("adaptive_control_ros", "controller_node",
                             ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml")],
                             log=tmp_path / "controller.log")
    plant = NodeProcess("plant_sim_ros", "plant_node",
                        ["--ros-args", "--params-file", str(PLANT_CONFIG), "-p", "model:=tr_robot",
                         "-p", "wait_for_subscribers:=2"], log=tmp_path / "plant.log")
    refused = []
    with controller:
        # the plant starts only once the controller's topics are matched with the harness's
        assert spin_until(node, lambda: node.ref_pub.get_subscription_count() > 0
                          and node.count_publishers(topics.CONTROLLER_STATE) > 0, 60), \
            (tmp_path / "controller.log").read_text()
        spin_until(node, lambda: False, 0.5)
        with plant:
            assert spin_until(node, lambda: len(node.held) == 1, 60), (tmp_path / "controller.log").read_text()
            result = node.set_parameters(kd=[150.0, 100.0])
            assert result.successful, result.reason
            node.publish_reference(node.held[0])
            assert spin_until(node, lambda: len(node.held) == 2, 60)
            refused.append(node.set_parameters(kd=[-5.0, 100.0]))
            refused.append(node.set_parameters(kd=[1.0, 2.0, 3.0]))
            refused.append(node.set_parameters(lambda0=2000.0))
            node.publish_reference(node.held[1])
            assert spin_until(node, lambda: len(node.answered()) >= steps, 60)
    node.destroy_node()

    assert [r.successful for r in refused] == [False, False, False]
    assert "kd" in refused[0].reason and "below the minimum 0.0" in refused[0].reason
    assert "kd: 3 values given, 2" in refused[1].reason
    assert "lambda0" in refused[2].reason
    answered = node.answered()
    stamps = sorted(answered)
    assert stamps[:steps] == pytest.approx([k * 1e-3 for k in range(steps)], abs=1e-12)
    assert len(node.commands) >= len(answered)

    law, gains, gains_type = replica("tr_composite.yaml")
    old = replica("tr_composite.yaml")[0]  # keeps KD = 100 throughout
    for k, stamp in enumerate(stamps[:steps]):
        q, dq, effort = node.states[stamp]
        q_d, dq_d, ddq_d = node.references[stamp]
        if k == 100:
            law.set_gains(make_gains(gains_type, {**gains, "kd": [150.0, 100.0]}))
        u = law.compute(q, dq, q_d, dq_d, ddq_d, effort).copy()
        assert np.abs(answered[stamp] - u).max() < 1e-12 * max(1.0, np.abs(u).max()), k
        if k <= 100:
            u_old = old.compute(q, dq, q_d, dq_d, ddq_d, effort)
        if k == 100:
            assert u - u_old == pytest.approx([-50.0 * law.sliding_variable[0], 0.0], abs=1e-9)
            assert abs(law.sliding_variable[0]) > 1e-4


def _joint_state(stamp: float, q, dq, effort=(0.0, 0.0), names=("x", "phi")) -> JointState:
    msg = JointState()
    msg.header.stamp.sec = int(stamp)
    msg.header.stamp.nanosec = int(round((stamp - int(stamp)) * 1e9))
    msg.name, msg.position, msg.velocity, msg.effort = list(names), list(q), list(dq), list(effort)
    return msg


def test_stamps_malformed_input_reannounce_and_reset(ros, tmp_path):
    """The harness plays the plant. Malformed joint states (a joint missing, NaN, wrong
    lengths, no effort for the composite law) and a reference with a wrong layout give no
    command; state-then-reference and reference-then-state each give one; a re-announced stamp
    whose answer was delivered gets no second command and does not advance the law; a stamp going back restarts the law."""
    node = Harness("harness_b", answer_states=False)
    states = {t: ([-0.35 + t, 0.52], [0.1, -0.2], [1.0, 2.0]) for t in (0.0, 0.001, 0.002, 0.003)}
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml")],
                     log=tmp_path / "controller.log"):
        assert spin_until(node, lambda: node.joint_pub.get_subscription_count() > 0
                          and node.ref_pub.get_subscription_count() > 0
                          and node.count_publishers(topics.CONTROLLER_STATE) > 0, 30)

        def settle():
            spin_until(node, lambda: False, 0.3)

        q, dq, u = states[0.0]
        node.publish_reference(0.0)
        for bad in (_joint_state(0.0, q[:1], dq[:1], u[:1], names=("x",)),
                    _joint_state(0.0, [np.nan, 0.5], dq, u),
                    _joint_state(0.0, q, dq[:1], u),
                    _joint_state(0.0, q, dq, ())):
            node.joint_pub.publish(bad)
        wrong = Layout((("stamp", 1), ("position", 2))).encode({"stamp": 0.0, "position": [0, 0]})
        node.ref_pub.publish(wrong)
        settle()
        assert node.controller == [] and node.commands == []

        node.joint_pub.publish(_joint_state(0.0, *states[0.0]))  # reference came first
        assert spin_until(node, lambda: len(node.controller) == 1, 10)
        node.joint_pub.publish(_joint_state(0.001, *states[0.001]))  # state first
        settle()
        assert len(node.controller) == 1
        node.publish_reference(0.001)
        assert spin_until(node, lambda: len(node.controller) == 2, 10)
        node.joint_pub.publish(_joint_state(0.001, *states[0.001]))  # re-announced
        settle()
        # the first answer reached a matched subscriber: it is not doubled (a copy would be
        # taken by the plant as the answer to its next state), and the law does not advance
        assert len(node.controller) == 2 and len(node.commands) == 2
        node.publish_reference(0.002)
        node.joint_pub.publish(_joint_state(0.002, *states[0.002]))
        assert spin_until(node, lambda: len(node.controller) == 3, 10)
        # plant reset: back to t = 0
        node.publish_reference(0.0)
        node.joint_pub.publish(_joint_state(0.0, *states[0.0]))
        assert spin_until(node, lambda: len(node.controller) == 4, 10)
    node.destroy_node()

    law = replica("tr_composite.yaml")[0]
    expected = []
    for t in (0.0, 0.001, 0.002):
        expected.append(law.compute(*map(np.asarray, states[t][:2]), *node.references[t],
                                    np.asarray(states[t][2])).copy())
    got = [c["effort"] for c in node.controller]
    assert np.abs(np.array(got[:3]) - expected).max() < 1e-12 * np.abs(expected).max()
    assert np.all(got[3] == got[0])  # restarted law, same first state: same command
    assert [float(c["stamp"][0]) for c in node.controller] == [0.0, 0.001, 0.002, 0.0]


@pytest.mark.parametrize("latest_only", [False, True])
def test_latest_state_only_skips_a_backlog(ros, tmp_path, latest_only):
    """A burst of 300 states, each with its reference, faster than the law computes: with the
    loop QoS the controller answers every one (lockstep: every state counts); with
    ``latest_state_only`` it answers the newest it finds and skips the backlog, the last state
    answered all the same (realtime: never a command from a stale state)."""
    node = Harness("harness_burst", answer_states=False)
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml"),
                      "-p", f"latest_state_only:={latest_only}"], log=tmp_path / "controller.log"):
        node.wait_for_controller()
        states = [_joint_state(k * 1e-3, [-0.35, 0.52], [0.0, 0.0]) for k in range(300)]
        stamps = [stamp_seconds(m.header.stamp) for m in states]
        for stamp, state in zip(stamps, states):
            node.publish_reference(stamp)
            node.joint_pub.publish(state)
        assert spin_until(node, lambda: node.controller
                          and float(node.controller[-1]["stamp"][0]) == stamps[-1], 30)
        spin_until(node, lambda: False, 0.5)
    answered = sorted(node.answered())
    print(f"latest_state_only={latest_only}: {len(answered)} of 300 states answered")
    assert answered[-1] == stamps[-1]
    if latest_only:
        assert len(answered) < 300
    else:
        assert answered == stamps


def test_states_before_any_reference_do_not_block_the_controller(ros, tmp_path):
    """A realtime plant ticking before the trajectory runs: 40 states arrive with no reference
    (more than the buffer of 16). The controller keeps the newest 16 states, so references
    arriving afterwards for stamps among them are answered, one command each."""
    node = Harness("harness_states_first", answer_states=False)
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml")],
                     log=tmp_path / "controller.log"):
        node.wait_for_controller()
        states = [_joint_state(k * 1e-3, [-0.35, 0.52], [0.0, 0.0]) for k in range(40)]
        stamps = [stamp_seconds(m.header.stamp) for m in states]
        for state in states:
            node.joint_pub.publish(state)
        spin_until(node, lambda: False, 0.5)
        assert node.controller == []
        for stamp in stamps[30:]:
            node.publish_reference(stamp)
        assert spin_until(node, lambda: len(node.controller) >= 10, 20)
        spin_until(node, lambda: False, 0.3)
    assert sorted(node.answered()) == stamps[30:]
