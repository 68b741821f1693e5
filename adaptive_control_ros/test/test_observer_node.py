"""observer_node in the ROS graph: one estimate per joint state in lockstep, with the
measurement's stamp, equal to the core observer's on the same inputs; a re-announced state
answered with the same estimate; malformed joint states dropped and counted; parameters
validated at start-up and at run time."""
from pathlib import Path

import numpy as np
import pytest
import yaml

from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until, wait_matched

CONFIG = Path(__file__).resolve().parents[1] / "config" / "xy_observer.yaml"
pytestmark = pytest.mark.ros


rclpy_context = pytest.fixture(scope="module")(rclpy_for_module)


@pytest.fixture
def ros(rclpy_context):
    import rclpy

    node = rclpy.create_node("observer_test")
    yield node
    node.destroy_node()


def joint_state(stamp_ns, names, position, velocity, effort):
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    msg.name = list(names)
    msg.position, msg.velocity, msg.effort = (list(map(float, v)) for v in (position, velocity, effort))
    return msg


def connect(ros, log):
    from sensor_msgs.msg import JointState

    from msgs_schema import qos, topics

    received = []
    pub = ros.create_publisher(JointState, topics.JOINT_STATES, qos.LOOP)
    sub = ros.create_subscription(JointState, topics.OBSERVER_JOINT_STATES, received.append, qos.LOOP)
    wait_matched(ros, 60, publishers=[pub], subscriptions=[sub], what=log.read_text())
    return pub, received


def first_answered(ros, pub, received, state) -> int:
    """``state`` again (as a lockstep plant re-announces) until the observer answers it: its
    reader has then matched (what it gets before is lost). Returns how many estimates came;
    later answers to the re-announcements, before the next state's, are that stamp's again."""
    for _ in range(120):
        pub.publish(state)
        if spin_until(ros, lambda: bool(received), 0.5):
            return len(received)
    raise AssertionError("the observer never answered")


def answers(received):
    """The estimates without the repeats of the first stamp's (answers to its re-announcements)."""
    if not received:
        return []
    first = received[0]
    return [first] + [m for m in received[1:] if m.header.stamp != first.header.stamp]


def test_one_estimate_per_state_with_its_stamp_equal_to_the_core(ros, tmp_path):
    from adaptive_control_ros.estimation.observer import JointObserver, pole_placement_gain
    from plant_sim_ros.plant import MujocoPlant

    p = yaml.safe_load(CONFIG.read_text())["observer"]["ros__parameters"]
    T = p["control_period"]
    core = JointObserver(
        T, pole_placement_gain(T, p["filter_pole_real"], p["filter_pole_imag"]), p["inertia"], p["friction"]
    )
    # names in another order than the plant's, plus an extra joint: matched by name
    plant = MujocoPlant("xy_table", control_period=T, physics_dt=0.001, position_noise_std=[6e-4, 9e-4],
                        encoder_resolution=[2 * np.pi / 4000] * 2)
    names = ["phi3", "extra", "phi1"]
    log = tmp_path / "observer.log"
    with NodeProcess("adaptive_control_ros", "observer_node", ["--ros-args", "--params-file", str(CONFIG)], log=log) as proc:
        pub, received = connect(ros, log)
        malformed = {
            5: dict(names=["phi3", "extra"]),  # phi1 missing
            9: dict(position=[np.nan, 0.0, 1.0]),
            13: dict(effort=[0.1]),
            17: "repeat",  # the last state re-announced (a lockstep plant still waiting)
        }
        expected = []
        for k in range(60):
            y = plant.measured_position()
            u = plant.applied_effort.copy()
            stamp = round(plant.time * 1e9)
            good = dict(names=names, position=[y[1], 0.0, y[0]], velocity=[1e3] * 3, effort=[u[1], 0.0, u[0]])
            bad = malformed.get(k)
            if bad == "repeat":
                pub.publish(joint_state(expected[-1][0], **{**good, "position": [9.0, 9.0, 9.0]}))
                expected.append(expected[-1])
            elif bad is not None:
                pub.publish(joint_state(stamp, **{**good, **bad}))
            if k == 0:
                first_answered(ros, pub, received, joint_state(stamp, **good))
            else:
                pub.publish(joint_state(stamp, **good))
            q_hat, dq_hat = core.update(y, u)
            expected.append((stamp, q_hat.copy(), dq_hat.copy()))
            # one estimate per state (the re-announced state 0's aside), none for the malformed
            # (an extra one would overshoot the count for good)
            assert spin_until(ros, lambda: len(answers(received)) == len(expected), 60.0), \
                log.read_text()
            plant.step([0.6 * np.sin(20 * plant.time) + 0.5, 0.2 * np.cos(15 * plant.time)])
        received = answers(received)
        assert len(received) == len(expected)
        for msg, (stamp, q_hat, dq_hat) in zip(received, expected):
            assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == stamp
            assert list(msg.name) == ["phi1", "phi3"]
            np.testing.assert_allclose(msg.position, q_hat, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(msg.velocity, dq_hat, rtol=1e-12, atol=1e-12)
        assert np.all(np.abs(dq_hat) > 0.1)  # it moved: the comparison is not of zeros
        assert proc.proc.poll() is None
    text = log.read_text()
    for reason in ("lack ['phi1']", "position holds a non-finite value", "effort has 1 values for 3 names"):
        assert reason in text, text
    assert "3 joint states dropped" in text and "4 joint states dropped" not in text


def test_bad_parameters_are_refused_with_the_reason(ros, tmp_path):
    from rclpy.parameter import Parameter
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.parameter_client import AsyncParameterClient

    from msgs_schema.parameter_calls import set_parameter

    # at start-up: the node does not start, saying why
    log = tmp_path / "bad.log"
    args = ["--ros-args", "--params-file", str(CONFIG), "-p", "filter_pole_imag:=[700.0, 37.27]"]
    with NodeProcess("adaptive_control_ros", "observer_node", args, log=log) as proc:
        proc.proc.wait(20)
        assert proc.proc.returncode != 0
    assert "aliases" in log.read_text()

    # at run time: refused, old value kept; a good value taken
    log = tmp_path / "observer.log"
    with NodeProcess("adaptive_control_ros", "observer_node", ["--ros-args", "--params-file", str(CONFIG)], log=log):
        client = AsyncParameterClient(ros, "observer")
        assert client.wait_for_services(60.0), log.read_text()

        def set_(name, value):  # sent again if its answer is lost (parameter_calls.set_parameter)
            successful, reason = set_parameter(ros, client, name,
                                               Parameter(name, value=value).get_parameter_value(),
                                               60.0)
            return SetParametersResult(successful=successful, reason=reason)

        for name, value, reason in [
            ("filter_pole_real", [10.0, -37.27], "stable continuous pole"),
            ("measurement_variance", [0.0, 8.4e-7], "must be > 0"),
            ("inertia", [4e-3], "1 values given, 2 expected"),
            ("gain_method", "kalman", "one of"),
        ]:
            result = set_(name, value)
            assert not result.successful and reason in result.reason, result.reason
        future = client.get_parameters(["filter_pole_real"])
        assert spin_until(ros, future.done, 60.0)
        assert list(future.result().values[0].double_array_value) == [-37.27, -37.27]
        assert set_("gain_method", "riccati").successful
        assert set_("process_variance", [300, 300]).successful  # integers taken as doubles
