"""param_client (and scripts/param.sh) against a node whose parameters are a msgs_schema
ParameterSet: an integer accepted for a double, an out-of-range value refused with the node's
reason and the old value kept, get, list and describe, and no such node."""
import subprocess
import threading
from pathlib import Path

import pytest

from msgs_schema.testing import executable, require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def tuned_node():
    require_isolated_network()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from msgs_schema.parameters import ParameterSet, ParameterSpec

    rclpy.init()
    node = rclpy.create_node("tuned")
    params = ParameterSet(node, [
        ParameterSpec("kd", "double", 100.0, "derivative gain", low=0.0, high=1000.0),
        ParameterSpec("law", "string", "direct", "adaptive law", choices=("direct", "composite")),
    ])
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node, params
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    thread.join(5)


def client(*args, timeout=60):
    cmd = [str(executable("adaptive_control_ros", "param_client")), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def test_set_integer_for_double_then_refuse_out_of_range(tuned_node):
    node, params = tuned_node
    ok = client("set", "/tuned", "kd", "50")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "Set parameter successful" in ok.stdout
    value = node.get_parameter("kd").value
    assert value == 50.0 and isinstance(value, float) and params["kd"] == 50.0

    refused = client("set", "tuned", "kd", "-1")
    assert refused.returncode == 1
    # the descriptor's range, checked by rclpy before the ParameterSet's own check
    assert refused.stdout.strip() == (
        "Setting parameter failed: Parameter kd out of range Min: 0.0, Max: 1000.0, value: -1.0")
    assert node.get_parameter("kd").value == 50.0 and params["kd"] == 50.0

    not_a_choice = client("set", "tuned", "law", "indirect")
    assert not_a_choice.returncode == 1
    assert not_a_choice.stdout.strip() == (
        "Setting parameter failed: law: 'indirect' is not one of direct, composite "
        "(law takes one of direct, composite, e.g. law:=direct)")
    assert params["law"] == "direct"

    wrong_type = client("set", "tuned", "law", "[1, 2]")
    assert wrong_type.returncode == 1
    # rclpy's reason, then what the parameter takes (its descriptor)
    assert wrong_type.stdout.strip() == ("Setting parameter failed: Wrong parameter type, "
                                         "expected 'Type.STRING' got 'Type.INTEGER_ARRAY'\n"
                                         "  law takes a string: adaptive law (one of: direct, "
                                         "composite)")
    assert node.get_parameter("law").value == "direct"


def test_get_list_describe(tuned_node):
    from rclpy.parameter import Parameter

    node, _ = tuned_node
    node.set_parameters([Parameter("kd", value=70.0)])
    got = client("get", "tuned", "kd")
    assert got.returncode == 0 and got.stdout.strip() == "double kd = 70.0"
    missing = client("get", "tuned", "nothing")
    assert missing.returncode == 1 and "has no parameter nothing" in missing.stdout
    listed = client("list", "tuned")
    assert listed.returncode == 0
    names = listed.stdout.split()
    assert {"kd", "law", "use_sim_time"} <= set(names)
    described = client("describe", "tuned", "kd")
    assert described.returncode == 0
    assert "Type: double" in described.stdout and "Range: from 0.0 to 1000.0" in described.stdout


def test_no_such_node_times_out_with_exit_2(tuned_node):
    out = client("--timeout", "1", "get", "/nobody", "kd")
    assert out.returncode == 2
    assert "node /nobody not found" in out.stderr


def test_param_sh_sets_through_the_client(tuned_node):
    node, _ = tuned_node
    out = subprocess.run(["bash", str(ROOT / "scripts/param.sh"), "set", "tuned", "kd", "25.5"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert node.get_parameter("kd").value == 25.5


class AnswerLost:
    """The tuned node's parameter client with the answers of the first ``lost`` sets dropped
    (the node takes the set, its reply never arrives: "failed to send response (timeout)"), or
    with the first ``unsent`` sets never sent at all."""

    def __init__(self, real, node, lost=0, unsent=0):
        self.real, self.node, self.lost, self.unsent, self.sets = real, node, lost, unsent, 0

    def set_parameters(self, parameters):
        from rclpy.task import Future

        from msgs_schema.testing import spin_until

        self.sets += 1
        if self.sets <= self.unsent:
            return Future()
        future = self.real.set_parameters(parameters)
        if self.sets <= self.unsent + self.lost:
            # taken: the node has answered (the caller never sees it) before the caller's
            # attempt can expire, however slow the machine
            assert spin_until(self.node, future.done, 60.0), "the node did not take the set"
            return Future()
        return future

    def get_parameters(self, names):
        return self.real.get_parameters(names)


@pytest.mark.parametrize("lost, unsent, sets", [(1, 0, 1), (0, 1, 2)])
def test_a_set_whose_answer_is_lost_is_not_taken_twice(tuned_node, lost, unsent, sets):
    """A set the node took but whose answer was lost is confirmed by get_parameters, not sent
    again (the node would announce a second change); a set that never arrived is sent again."""
    import rclpy
    from rcl_interfaces.msg import ParameterEvent
    from rclpy.parameter import get_parameter_value
    from rclpy.parameter_client import AsyncParameterClient

    from msgs_schema.parameter_calls import set_parameter
    from msgs_schema.testing import spin_until

    node, params = tuned_node
    setter = rclpy.create_node("setter")
    try:
        events = []
        sub = setter.create_subscription(
            ParameterEvent, "/parameter_events",
            lambda e: events.extend(p.value.double_value for p in e.changed_parameters
                                    if e.node == "/tuned" and p.name == "kd"), 100)
        # the writers of /tuned and of this node itself (both volatile: match before the set)
        assert spin_until(setter, lambda: sub.get_publisher_count() >= 2, 60.0)
        real = AsyncParameterClient(setter, "tuned")
        assert real.wait_for_services(60.0)
        value = 321.0 + lost
        wrapped = AnswerLost(real, setter, lost=lost, unsent=unsent)
        ok, reason = set_parameter(setter, wrapped, "kd", get_parameter_value(str(value)), 60.0,
                               attempt_s=0.2)
        assert ok, reason
        assert params["kd"] == value and wrapped.sets == sets
        assert spin_until(setter, lambda: value in events, 60.0), events
        assert events.count(value) == 1, events
    finally:
        setter.destroy_node()
