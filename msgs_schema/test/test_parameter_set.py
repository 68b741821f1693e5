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


def gain_specs():
    """A per-joint gain without a fixed length (one for all) and one of fixed length."""
    return [ParameterSpec("kv", "double_array", [100.0], "one per joint, or one for all",
                          low=0.0, high=1e4),
            ParameterSpec("q0", "double_array", [0.0, 0.0], "q(0)", length=2)]


@pytest.mark.parametrize("override", [Parameter("kv", Parameter.Type.INTEGER, 50),
                                      Parameter("kv", Parameter.Type.DOUBLE, 50.0)])
def test_one_number_for_an_array_at_start_up_and_run_time(override):
    require_isolated_network()
    rclpy.init()
    try:
        n = Node("scalar_array", parameter_overrides=[override])
        ps = ParameterSet(n, gain_specs())
        assert ps["kv"] == [50.0] and n.get_parameter("kv").type_ == Parameter.Type.DOUBLE_ARRAY
        (r,) = n.set_parameters([Parameter("kv", Parameter.Type.INTEGER, 70)])
        assert r.successful and ps["kv"] == [70.0]
        # a fixed length refuses one number with what it takes
        (r,) = n.set_parameters([Parameter("q0", Parameter.Type.DOUBLE, 1.0)])
        assert not r.successful and "1 values given, 2 expected" in r.reason
        assert 'q0 takes a list of 2 numbers, e.g. "q0:=[1.0, 1.0]"' in r.reason
        assert ps["q0"] == [0.0, 0.0]
    finally:
        rclpy.shutdown()


def test_wrong_type_at_start_up_says_what_is_accepted():
    require_isolated_network()
    rclpy.init()
    try:
        n = Node("wrong_type", parameter_overrides=[Parameter("kv", Parameter.Type.STRING, "x")])
        with pytest.raises(ValueError, match=r"kv: 'x' \(string\) is not accepted: kv takes "
                                             r"one number \(for all\) or a list of numbers "
                                             r"in \[0, 10000\]"):
            ParameterSet(n, gain_specs())
    finally:
        rclpy.shutdown()


def test_undeclared_override_refused_when_own_warned_when_shared(tmp_path):
    from msgs_schema.parameters import check_undeclared

    shared = tmp_path / "shared.yaml"
    shared.write_text("/**:\n  ros__parameters:\n    kvv: 5.0\n    joint_damping: [1.0]\n")
    own = tmp_path / "own.yaml"
    own.write_text("typo_node:\n  ros__parameters:\n    kvv: 5.0\n")
    require_isolated_network()
    for args, refused in ((["--params-file", str(shared)], None),
                          (["--params-file", str(own)], f"kvv (from {own}, section typo_node)"),
                          (["-p", "q_0:=[1.0, 2.0]"], "q_0 (from -p q_0:=[1.0, 2.0])")):
        rclpy.init()
        try:
            n = Node("typo_node", cli_args=["--ros-args", *args], use_global_arguments=False)
            ParameterSet(n, gain_specs())
            if refused is None:
                warnings = check_undeclared(n, ["--ros-args", *args])
                assert warnings == [
                    f"kvv (from {shared}, section /**) is not a parameter of /typo_node; "
                    "closest: kv: ignored here, another node reading the section may take it",
                    f"joint_damping (from {shared}, section /**) is not a parameter of "
                    "/typo_node: ignored here, another node reading the section may take it"]
            else:
                with pytest.raises(ValueError) as err:
                    check_undeclared(n, ["--ros-args", *args])
                assert str(err.value).startswith(f"{refused} is not a parameter of /typo_node; "
                                                 f"closest: {'kv' if 'kvv' in refused else 'q0'}")
        finally:
            rclpy.shutdown()
