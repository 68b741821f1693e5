"""ParameterSet in a real rclpy node (no graph needed: no other process, but rclpy.init opens
DDS, so the test runs in the loopback-only namespace)."""
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.testing import require_isolated_network

pytestmark = pytest.mark.ros


def specs():
    return [
        ParameterSpec("kd", "double", 100.0, "damping gain", low=0.0, high=1e4),
        ParameterSpec("kp", "double_array", [1.0, 1.0], "gains", low=0.0, high=10.0, length=2),
        ParameterSpec("mode", "string", "a", "mode", choices=("a", "b")),
        ParameterSpec("robot", "string", "arm3", "robot", read_only=True),
    ]


def ratio_check(values):
    return "kd must exceed 10 kp" if values["kd"] <= 10 * max(values["kp"]) else None


@pytest.fixture
def node():
    require_isolated_network()
    rclpy.init()
    n = Node("params_under_test", parameter_overrides=[
        Parameter("kd", Parameter.Type.INTEGER, 50),
        Parameter("kp", Parameter.Type.INTEGER_ARRAY, [2, 3]),
    ])
    yield n
    n.destroy_node()
    rclpy.shutdown()


def test_start_up_integers_accepted_as_doubles(node):
    changes = []
    ps = ParameterSet(node, specs(), check_all=ratio_check, on_change=changes.append)
    assert ps["kd"] == 50.0 and isinstance(ps["kd"], float)
    assert ps["kp"] == [2.0, 3.0]
    assert node.get_parameter("kd").type_ == Parameter.Type.DOUBLE
    (r,) = node.set_parameters([Parameter("kd", Parameter.Type.INTEGER, 70)])
    assert r.successful and ps["kd"] == 70.0 and changes == [{"kd": 70.0}]


@pytest.mark.parametrize("param, reason", [
    (Parameter("kd", Parameter.Type.DOUBLE, float("nan")), "out of range"),  # rclpy's check
    (Parameter("kp", Parameter.Type.DOUBLE_ARRAY, [1.0, float("inf")]), "not finite"),
    (Parameter("kp", Parameter.Type.DOUBLE_ARRAY, [1.0]), "1 values given, 2 expected"),
    (Parameter("kp", Parameter.Type.DOUBLE_ARRAY, [1.0, 20.0]), "above the maximum"),
    (Parameter("mode", Parameter.Type.STRING, "c"), "not one of a, b"),
    (Parameter("kd", Parameter.Type.STRING, "fast"), "Wrong parameter type"),
    (Parameter("kd", Parameter.Type.DOUBLE, 20.0), "kd must exceed 10 kp"),
    (Parameter("robot", Parameter.Type.STRING, "tr_robot"), "read-only"),
])
def test_bad_values_refused_with_reason_old_value_kept(node, param, reason):
    ps = ParameterSet(node, specs(), check_all=ratio_check)
    before = dict(ps.values)
    (r,) = node.set_parameters([param])
    assert not r.successful and reason in r.reason
    assert ps.values == before
    assert node.get_parameter(param.name).value == (
        before[param.name] if not isinstance(before[param.name], list) else pytest.approx(before[param.name]))


def test_bad_start_up_value_refused():
    require_isolated_network()
    rclpy.init()
    try:
        n = Node("bad_start", parameter_overrides=[Parameter("mode", Parameter.Type.STRING, "z")])
        with pytest.raises(rclpy.exceptions.InvalidParameterValueException, match="not one of"):
            ParameterSet(n, specs())
        n2 = Node("bad_ratio", parameter_overrides=[Parameter("kd", Parameter.Type.DOUBLE, 5.0)])
        with pytest.raises(ValueError, match="kd must exceed 10 kp"):
            ParameterSet(n2, specs(), check_all=ratio_check)
    finally:
        rclpy.shutdown()


def test_empty_array_default_is_a_programming_error():
    with pytest.raises(ValueError, match="non-empty default"):
        ParameterSpec("x", "double_array", [], "x")
