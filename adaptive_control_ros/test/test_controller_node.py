"""controller_node on the ROS graph (loopback-only namespace): lockstep with the plant node,
the command of every stamp equal to the core law's, gains through the standard set_parameters
service, malformed input dropped, re-announced stamps, plant reset."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from adaptive_control_ros.build import LAWS, build_law, make_gains
from msgs_schema import qos, topics
from msgs_schema.layouts import Encoder, Layout, controller_state_layout, reference_layout, stamp_seconds
from msgs_schema.parameter_calls import set_parameter
from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until, wait_matched
from trajectory_ros.generators import make_trajectory

pytestmark = pytest.mark.ros

CONFIG = Path(__file__).resolve().parents[1] / "config"
PLANT_CONFIG = Path(__file__).resolve().parents[2] / "plant_sim_ros" / "config" / "tr_robot.yaml"
STATE_LAYOUT = controller_state_layout(2, 3, 0, with_estimator=True)


ros = pytest.fixture(scope="module")(rclpy_for_module)


def replica(config: str):
    """The core law the node runs, from the same parameter file (build.build_law, as the node
    builds it), its gain values and gains type."""
    values = yaml.safe_load((CONFIG / config).read_text())["/**"]["ros__parameters"]
    law = build_law(values)
    gains_type = LAWS[values["controller"]][1]
    return law, {f: getattr(law.gains, f) for f in gains_type.__dataclass_fields__}, gains_type


class Harness(Node):
    """Trajectory side of the loop: one reference per new state stamp (unless held), and a
    recorder of states, commands and controller states."""

    def __init__(self, name: str, answer_states: bool = True, layout: Layout = STATE_LAYOUT):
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
        self.readers = [
            self.create_subscription(Float64MultiArray, topics.EFFORT_COMMANDS,
                                     lambda m: self.commands.append(list(m.data)), qos.LOOP),
            self.create_subscription(Float64MultiArray, topics.CONTROLLER_STATE,
                                     lambda m: self.controller.append(layout.decode(m)),
                                     qos.LOOP)]
        self.client = AsyncParameterClient(self, "controller")

    def _on_state(self, msg: JointState) -> None:
        stamp = stamp_seconds(msg.header.stamp)
        if not self.answer_states:
            return
        if stamp in self.states:  # re-announced: unanswered, its reference may have been lost
            if stamp in self.references and stamp not in self.answered():
                self.publish_reference(stamp)
            return
        idx = [list(msg.name).index(j) for j in ("x", "phi")]
        self.states[stamp] = tuple(np.asarray(f)[idx] for f in (msg.position, msg.velocity, msg.effort))
        if len(self.states) - 1 in self.hold_at:
            self.held.append(stamp)
        else:
            self.publish_reference(stamp)

    def wait_for_controller(self) -> None:
        """Until both ends of the harness's connections with the controller have matched:
        the harness's own ends by their counts, the controller's by a handshake."""
        wait_matched(self, 60, publishers=[self.joint_pub, self.ref_pub],
                     subscriptions=self.readers)

    def handshake(self, stamp: float, q=(-0.35, 0.52), dq=(0.0, 0.0), effort=(0.0, 0.0)) -> None:
        """As a lockstep plant does: state and reference of ``stamp`` again until the
        controller answers it (its readers have then matched the harness; what a reader gets
        before that is lost). The controller answers a repeated stamp once."""
        self.wait_for_controller()
        for _ in range(120):
            self.publish_reference(stamp)
            self.joint_pub.publish(_joint_state(stamp, q, dq, effort))
            if spin_until(self, lambda: stamp in self.answered(), 1.0):
                return
        raise AssertionError(f"the controller never answered stamp {stamp}")

    def barrier(self, stamp: float) -> None:
        """A state and reference of a new ``stamp``, answered: everything the controller
        published before its answer has arrived (one writer per topic delivers in order)."""
        n_commands = len(self.commands)
        self.publish_reference(stamp)
        self.joint_pub.publish(_joint_state(stamp, (-0.35, 0.52), (0.0, 0.0)))
        assert spin_until(self, lambda: stamp in self.answered()
                          and len(self.commands) > n_commands, 60), f"no answer to {stamp}"

    def publish_reference(self, stamp: float) -> None:
        q, dq, ddq = self.reference(stamp)
        self.references[stamp] = (q, dq, ddq)
        self.ref_pub.publish(self.encoder.encode({"stamp": stamp, "position": q, "velocity": dq,
                                                  "acceleration": ddq}))

    def set_parameters(self, **values):
        """The result of setting one value, sent again if its answer is lost
        (``parameter_calls.set_parameter``)."""
        ((name, value),) = values.items()
        assert self.client.wait_for_services(timeout_sec=60.0)
        ok, reason = set_parameter(self, self.client, name,
                                   Parameter(name, value=value).to_parameter_msg().value, 60.0)
        return SetParametersResult(successful=ok, reason=reason)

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
        # (the plant re-announces a state until it is answered, the harness then its reference)
        node.wait_for_controller()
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
    lengths) and a reference with a wrong layout give no
    command; state-then-reference and reference-then-state each give one; a re-announced stamp
    whose answer was delivered gets no second command and does not advance the law; a stamp
    going back restarts the law. No waiting for an absence: each step is followed by an answer
    the controller can only give after it (its topics deliver in order), and the commands and
    the law's values are checked in full at the end."""
    node = Harness("harness_b", answer_states=False)
    states = {t: ([-0.35 + t, 0.52], [0.1, -0.2], [1.0, 2.0])
              for t in (0.0, 0.001, 0.002, 0.003)}
    answered = lambda t: spin_until(node, lambda: t in node.answered(), 60)  # noqa: E731
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml")],
                     log=tmp_path / "controller.log"):
        node.handshake(0.0, *states[0.0])  # reference first, then the state (again until answered)
        node.publish_reference(0.001)
        q, dq, u = states[0.001]
        for bad in (_joint_state(0.001, q[:1], dq[:1], u[:1], names=("x",)),
                    _joint_state(0.001, [np.nan, 0.5], dq, u),
                    _joint_state(0.001, q, dq[:1], u)):
            node.joint_pub.publish(bad)
        wrong = Layout((("stamp", 1), ("position", 2))).encode({"stamp": 0.001, "position": [0, 0]})
        node.ref_pub.publish(wrong)
        node.joint_pub.publish(_joint_state(0.001, *states[0.001]))  # reference came first
        assert answered(0.001)
        node.joint_pub.publish(_joint_state(0.002, *states[0.002]))  # state first
        node.publish_reference(0.002)
        assert answered(0.002)
        node.joint_pub.publish(_joint_state(0.002, *states[0.002]))  # re-announced
        node.publish_reference(0.003)
        node.joint_pub.publish(_joint_state(0.003, *states[0.003]))
        assert answered(0.003) and spin_until(node, lambda: len(node.commands) >= 4, 60)
        # plant reset: back to t = 0
        node.publish_reference(0.0)
        node.joint_pub.publish(_joint_state(0.0, *states[0.0]))
        assert spin_until(node, lambda: len(node.controller) == 5 and len(node.commands) >= 5, 60)
        drops = (tmp_path / "controller.log")
        assert spin_until(node, lambda: "3 joint states dropped" in drops.read_text()
                          and "1 references dropped" in drops.read_text(), 60), drops.read_text()
    node.destroy_node()

    law = replica("tr_composite.yaml")[0]
    expected = []
    for t in (0.0, 0.001, 0.002, 0.003):
        expected.append(law.compute(*map(np.asarray, states[t][:2]), *node.references[t],
                                    np.asarray(states[t][2])).copy())
    got = [c["effort"] for c in node.controller]
    # the malformed states gave no command, the re-announced one no second one: 5 commands
    assert len(node.commands) == 5, node.commands
    assert np.abs(np.array(got[:4]) - expected).max() < 1e-12 * np.abs(expected).max()
    assert np.all(got[4] == got[0])  # restarted law, same first state: same command
    assert [float(c["stamp"][0]) for c in node.controller] == [0.0, 0.001, 0.002, 0.003, 0.0]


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
        node.handshake(0.0)
        states = [_joint_state(k * 1e-3, [-0.35, 0.52], [0.0, 0.0]) for k in range(1, 301)]
        stamps = [stamp_seconds(m.header.stamp) for m in states]
        for stamp, state in zip(stamps, states):
            node.publish_reference(stamp)
            node.joint_pub.publish(state)
        assert spin_until(node, lambda: node.controller
                          and float(node.controller[-1]["stamp"][0]) == stamps[-1], 60)
    answered = sorted(node.answered())[1:]  # after the handshake's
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
        node.handshake(0.0)
        states = [_joint_state(k * 1e-3, [-0.35, 0.52], [0.0, 0.0]) for k in range(1, 41)]
        stamps = [stamp_seconds(m.header.stamp) for m in states]
        for state in states:
            node.joint_pub.publish(state)
        for stamp in stamps[30:]:
            node.publish_reference(stamp)
        assert spin_until(node, lambda: len(node.controller) >= 11, 60)
        node.barrier(0.1)  # any other answer would have come before this one
    assert sorted(node.answered()) == [0.0, *stamps[30:], 0.1]


def test_a_pid_law_runs_on_joint_states_without_effort(ros, tmp_path):
    """pid on the TR-robot fed joint states with an empty effort field (as many ros2_control
    robots publish) and a constant error e = q_d - q = 0.05: every command equals the core law
    fed no applied effort, whose integral grows by e T per step (the integral acts: it is not
    frozen for want of an effort echo)."""
    node = Harness("harness_pid", answer_states=False,
                   layout=controller_state_layout(2, 0, 2, with_estimator=False))
    stamps = [k * 1e-3 for k in range(6)]
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "-p", "controller:=pid", "-p", "model:=tr_robot"],
                     log=tmp_path / "controller.log"):
        q = lambda t: node.reference(t)[0] - 0.05  # noqa: E731
        node.handshake(0.0, q(0.0), (0.0, 0.0), ())
        for t in stamps[1:]:
            node.publish_reference(t)
            node.joint_pub.publish(_joint_state(t, q(t), (0.0, 0.0), ()))
            assert spin_until(node, lambda: t in node.answered(), 60), \
                (tmp_path / "controller.log").read_text()
    node.destroy_node()
    law = build_law({"controller": "pid", "model": "tr_robot"})
    answered = node.answered()
    for t in stamps:
        u = law.compute(q(t), np.zeros(2), *node.references[t], None)
        np.testing.assert_allclose(answered[t], u, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(law.integral, len(stamps) * 0.05 * 1e-3, rtol=1e-9)


def test_composite_without_effort_commands_its_joints_in_their_order(ros, tmp_path):
    """composite on the TR-robot with ``joints`` [phi, x], fed joint states with no effort
    field, their joints in any order among one it does not drive: every command is the core
    law's effort in [phi, x] order (gear 1), the law fed its own last effort as the applied one
    (zero before the first command and again after the plant's reset), said once in the log;
    a state that carries an effort again is read as given; /controller/state stays in the
    model's order."""
    node = Harness("harness_effortless", answer_states=False)
    names = {0.001: ("phi", "gripper", "x"), 0.002: ("gripper", "x", "phi")}
    states = [(k * 1e-3, [-0.35 + 0.01 * k, 0.52 - 0.02 * k], [0.1 * k, -0.2], ())
              for k in range(5)]
    states[3] = (*states[3][:3], (1.5, -2.5))  # one state with its effort
    states.append(states[0])  # the plant reset
    log = tmp_path / "controller.log"
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml"),
                      "-p", "joints:=[phi, x]"], log=log):
        t, q, dq, effort = states[0]
        node.handshake(t, q, dq, effort)
        for i, (t, q, dq, effort) in enumerate(states[1:], start=2):
            order = names.get(t, ("x", "phi")) if i < len(states) else ("x", "phi")
            by_name = {"x": (q[0], dq[0]), "phi": (q[1], dq[1]), "gripper": (0.04, 0.0)}
            msg = _joint_state(t, [by_name[j][0] for j in order], [by_name[j][1] for j in order],
                               effort, names=order)
            if effort:
                msg.effort = [{"x": effort[0], "phi": effort[1], "gripper": 0.0}[j] for j in order]
            node.publish_reference(t)
            node.joint_pub.publish(msg)
            assert spin_until(node, lambda: len(node.controller) == i
                              and len(node.commands) == i, 60), log.read_text()
    node.destroy_node()

    law = replica("tr_composite.yaml")[0]
    last = np.zeros(2)
    expected = []
    for k, (t, q, dq, effort) in enumerate(states):
        if k == len(states) - 1:
            law.reset()
            last = np.zeros(2)
        applied = np.asarray(effort, dtype=float) if effort else last
        last = law.compute(np.asarray(q), np.asarray(dq), *node.references[t], applied).copy()
        expected.append(last)
    expected = np.array(expected)
    got = np.array([c["effort"] for c in node.controller])
    assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()
    np.testing.assert_array_equal(np.array(node.commands), got[:, ::-1])
    np.testing.assert_array_equal(got[-1], got[0])  # the reset: the first state's command again
    assert log.read_text().count("joint states without an effort field") == 1, log.read_text()


@pytest.mark.parametrize("joints, reason", [
    ("[x, theta]", "joints ['theta'] are not joints of the model (its joints: ['x', 'phi'])"),
    ("[x]", "joints lack the model's joints ['phi']")])
def test_joints_the_model_does_not_have_are_refused_at_start_up(ros, tmp_path, joints, reason):
    log = tmp_path / "controller.log"
    with NodeProcess("adaptive_control_ros", "controller_node",
                     ["--ros-args", "--params-file", str(CONFIG / "tr_composite.yaml"),
                      "-p", f"joints:={joints}"], log=log) as controller:
        code = controller.proc.wait(120)
    assert code == 2 and "refused to start" in log.read_text() \
        and reason in log.read_text(), log.read_text()
