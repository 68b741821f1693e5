"""trajectory_node in a ROS graph (run in the loopback-only namespace: scripts/ns.sh).

A test node plays the lockstep plant: it publishes a joint state, waits for the reference with
that stamp, then publishes the next one, 1 ms of sim time later.
"""
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, topics
from msgs_schema.layouts import reference_layout
from msgs_schema.parameter_calls import set_parameter
from msgs_schema.testing import NodeProcess, spin_until, rclpy_for_module
from trajectory_ros.generators import Schedule, make_trajectory

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parents[1] / "config"


ros = pytest.fixture(scope="module")(rclpy_for_module)


class LockstepPlant:
    """Publishes joint states and collects the references that answer them."""

    def __init__(self, joint_names):
        self.node = rclpy.create_node("lockstep_plant")
        self.names = list(joint_names)
        self.layout = reference_layout(len(self.names))
        self.publisher = self.node.create_publisher(JointState, topics.JOINT_STATES, qos.LOOP)
        self.references = []
        self.node.create_subscription(
            Float64MultiArray, topics.REFERENCE, lambda m: self.references.append(self.layout.decode(m)), qos.LOOP
        )

    @staticmethod
    def stamp(k: int) -> float:
        """Stamp of state k in seconds, converted as the nodes convert stamps."""
        return k // 1000 + (k % 1000) * 1_000_000 * 1e-9

    def publish(self, k: int, names=None) -> float:
        """Joint state k of a 1 kHz plant; returns its stamp in seconds."""
        msg = JointState(name=self.names if names is None else names)
        msg.header.stamp.sec, msg.header.stamp.nanosec = k // 1000, (k % 1000) * 1_000_000
        msg.position = [0.0] * len(msg.name)
        self.publisher.publish(msg)
        return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

    def connect(self, timeout=60.0):
        """Re-announce state 0 every 50 ms until the node answers (as the plant does). Answers
        to re-announcements still in flight come before the answer to state 1 (one writer
        delivers in order): ``announced`` counts them afterwards."""
        for _ in range(int(timeout / 0.05)):
            self.publish(0)
            if spin_until(self.node, lambda: bool(self.references), 0.05):
                return
        raise AssertionError("no reference within the timeout")

    def announced(self) -> int:
        """How many references answered state 0 (each of its stamp) before state 1's."""
        return next(i for i, r in enumerate(self.references) if r["stamp"][0] != 0.0)

    def step(self, k: int, timeout=60.0) -> float:
        """Publish state k, wait for the node's answer (the reference of its stamp, or with
        publish_ahead that of the next stamp: a new reference of stamp k or later, which no
        late answer to an earlier state has) and check that the reference of stamp k is in."""
        count = len(self.references)
        stamp = self.publish(k)
        answered = spin_until(self.node, lambda: any(
            r["stamp"][0] >= stamp for r in self.references[count:]), timeout)
        assert answered and self.reference_at(stamp) is not None, f"no answer to state {k}"
        return stamp

    def reference_at(self, stamp: float):
        """The latest reference received with ``stamp``, or None."""
        return next((r for r in reversed(self.references) if r["stamp"][0] == stamp), None)

    def set(self, name, value):
        """(successful, reason) of setting one value; sent again if its answer is lost
        (``parameter_calls.set_parameter``)."""
        client = AsyncParameterClient(self.node, "trajectory")
        assert client.wait_for_services(60.0)
        return set_parameter(self.node, client, name,
                             Parameter(name, value=value).to_parameter_msg().value, 60.0)


@pytest.mark.parametrize("ahead", [True, False])
def test_one_reference_per_state_stamp_over_1000_ticks(ros, tmp_path, ahead):
    """One reference per state: of its stamp, or (publish_ahead) of the next stamp, whose own
    reference came with the state before; a re-announced state gets its reference again."""
    g = make_trajectory("tr_circle", "tr_robot")
    log = tmp_path / "trajectory_node.log"
    with NodeProcess("trajectory_ros", "trajectory_node", ["--ros-args", "--params-file",
                     str(CONFIG / "tr_circle.yaml"), "-p", f"publish_ahead:={ahead}"], log=log):
        plant = LockstepPlant(g.joint_names)
        plant.connect()
        stamps = [0.0] + [plant.step(k) for k in range(1, 1000)]
        repeat = plant.step(999)  # a re-announced state gets the same reference again
        plant.step(1000)  # its answer comes after anything else the node sent
        plant.node.destroy_node()
    announced = plant.announced()
    refs = plant.references[:-1]  # up to the answer to state 1000
    # every re-announcement of state 0 answered with the same reference
    assert all(np.array_equal(r["position"], refs[0]["position"]) for r in refs[:announced])
    got = [float(r["stamp"][0]) for r in refs[announced - 1:]]
    # the stamp of state 1000, had it come, converted as the nodes convert stamps
    assert got == (stamps + [1.0] if ahead else stamps) + [repeat]
    for stamp, ref in zip(got, refs[announced - 1:]):
        q, dq, ddq = g(stamp)
        np.testing.assert_array_equal(ref["position"], q)
        np.testing.assert_array_equal(ref["velocity"], dq)
        np.testing.assert_array_equal(ref["acceleration"], ddq)
    first = next(r for r in refs[:-1] if r["stamp"][0] == repeat)
    assert np.array_equal(refs[-1]["position"], first["position"])


def test_parameter_changes_rephased_or_refused(ros, tmp_path):
    g = make_trajectory("tr_circle", "tr_robot")
    log = tmp_path / "trajectory_node.log"
    with NodeProcess("trajectory_ros", "trajectory_node", ["--ros-args", "-p", "trajectory:=tr_circle",
                     "-p", "model:=tr_robot"], log=log) as process:
        plant = LockstepPlant(g.joint_names)
        plant.connect()
        for k in range(1, 201):
            plant.step(k)
        jump = np.abs(make_trajectory("tr_circle", "tr_robot", center=[0.0, 0.3])(0.201)[0] - g(0.201)[0])
        joint = g.joint_names[int(np.argmax(jump))]
        refused = {
            "radius": (0.5, "out of the pendulum's reach: |yM| + r = 0.875 m"),
            "center": ([0.0, 0.3], f"q_d of joint {joint!r} jump by {jump.max():.3g} at t = 0.201000 s"),
            "time_scale": (-1.0, "time_scale must be finite and >= 0"),
            "trajectory": ("sines", "read-only"),
        }
        for name, (value, reason) in refused.items():
            successful, why = plant.set(name, value)
            assert not successful and reason in why, (name, why)
        # the running reference is unchanged
        plant.step(201)
        np.testing.assert_array_equal(plant.reference_at(plant.stamp(202))["position"],
                                      g(plant.stamp(202))[0])
        # a new angular speed is re-phased: the position goes on from where it was (from the
        # reference after the one published ahead, 0.202 s)
        successful, why = plant.set("omega", 2.0)
        assert successful, why
        faster = make_trajectory("tr_circle", "tr_robot", omega=2.0)
        expected = Schedule(g).replaced(faster, 0.0, 1.0, 0.202)
        for k in range(202, 400):
            plant.step(k)
        for k in range(203, 401):
            reference = plant.reference_at(plant.stamp(k))
            np.testing.assert_allclose(reference["position"], expected(k * 1e-3)[0], atol=1e-12)
            np.testing.assert_allclose(reference["velocity"], expected(k * 1e-3)[1], atol=1e-12)
        before = plant.reference_at(plant.stamp(202))["position"]
        after = plant.reference_at(plant.stamp(203))["position"]
        jump = np.abs(after - before).max()  # one 1 ms step at the new speed: a few mm, no jump
        assert jump < 1.01e-3 * np.abs(expected(0.202)[1]).max()
        assert np.abs(faster(0.202)[0] - before).max() > 0.05  # without re-phasing it would jump
        # malformed joint states (another robot's joints) are dropped and counted
        count = len(plant.references)
        plant.publish(400, names=["q1", "q2"])
        plant.step(400)  # answered once: the malformed state before it got no answer
        assert len(plant.references) == count + 1
        assert process.proc.poll() is None
        plant.node.destroy_node()
    text = log.read_text()
    assert ("1 joint states dropped (1 since the last report): 1 x its joints ['q1', 'q2'] "
            "lack ['x', 'phi']") in text
    assert "parameter refused: circle out of the pendulum's reach" in text


@pytest.mark.parametrize("config", ["xy_circle", "arm_lines", "arm_trapezoid_line", "arm_setpoint",
                                    "arm_fourier", "ur5_fourier", "panda_fourier"])
def test_parameter_files_drive_their_generators(ros, tmp_path, config):
    params = yaml.safe_load((CONFIG / f"{config}.yaml").read_text())["/**"]["ros__parameters"]
    data = {k: v for k, v in params.items() if k not in ("trajectory", "model", "start_time", "time_scale")}
    g = make_trajectory(params["trajectory"], params["model"], **data)
    with NodeProcess("trajectory_ros", "trajectory_node", ["--ros-args", "--params-file",
                     str(CONFIG / f"{config}.yaml")], log=tmp_path / "log"):
        plant = LockstepPlant(g.joint_names)
        plant.connect()
        stamp = plant.step(123)
        plant.node.destroy_node()
    np.testing.assert_array_equal(plant.reference_at(stamp)["position"], g(stamp)[0])


def test_invalid_start_up_parameters_stop_the_node_with_the_reason(ros, tmp_path):
    log = tmp_path / "log"
    with NodeProcess("trajectory_ros", "trajectory_node", ["--ros-args", "-p", "trajectory:=arm_lines",
                     "-p", "model:=arm3", "-p", "waypoints:=[0.6, 0.0, 0.3, 1.5, 0.0, 0.4]"],
                     log=log) as process:
        code = process.proc.wait(30)
    assert code == 2
    assert "way-point 1 [1.5, 0.0, 0.4] is out of reach" in log.read_text()
