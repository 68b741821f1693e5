"""analyze on bags written from known synthetic data: the summary's numbers equal the analytic
values and those recomputed here from the bag (no ROS processes: serialization only)."""
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from adaptive_control_ros.recording import analysis
from adaptive_control_ros.recording.bag_reader import pair_by_stamp, read_bag, seconds_array_ns
from adaptive_control_ros.recording.bag_recorder import BagWriter
from msgs_schema.topics import TOPIC_TYPES
from msgs_schema import topics
from msgs_schema.layouts import controller_state_layout, reference_layout

ROOT = Path(__file__).resolve().parents[2]
T = 1e-3
STEPS = 2000
A_TRUE = np.array([5.0, 2.5, 2.33])
A_0 = np.array([3.0, 2.0, 2.0])
TAU = 0.25
BASE_NS = 1_700_000_000_000_000_000
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def errors(t, scale):
    """e = q - q_d per joint (x, phi) and e' = q' - q_d'."""
    e = np.stack([scale * 0.02 * np.exp(-t / 0.2), 0.005 * np.sin(2 * np.pi * 5 * t)], axis=1)
    de = np.stack([np.where(t < 1.0, 0.1, 0.0), -0.2 * t], axis=1)
    return e, de


def parameter_event(node, kind, name, value, stamp_s):
    """ParameterEvent CDR made with the rosbags typestore: rclpy's serialize_message of this type
    ends with bytes past the message (rmw's size estimate), which rosbags refuses."""
    types = TYPESTORE.types
    unset = dict(bool_value=False, integer_value=0, string_value="",
                 byte_array_value=np.zeros(0, np.uint8), bool_array_value=np.zeros(0, bool),
                 integer_array_value=np.zeros(0, np.int64), double_array_value=np.zeros(0),
                 string_array_value=[])
    value = types["rcl_interfaces/msg/ParameterValue"](type=3, double_value=value, **unset)
    lists = {f"{k}_parameters": [] for k in ("new", "changed", "deleted")}
    lists[f"{kind}_parameters"] = [types["rcl_interfaces/msg/Parameter"](name=name, value=value)]
    event = types["rcl_interfaces/msg/ParameterEvent"](
        stamp=types["builtin_interfaces/msg/Time"](sec=int(stamp_s), nanosec=0), node=node, **lists)
    return bytes(TYPESTORE.serialize_cdr(event, "rcl_interfaces/msg/ParameterEvent"))


def write_bag(path, scale=1.0):
    """2000 lockstep samples at 1 ms, a repeated first state, one malformed reference and a
    parameter change (kd 100 -> 50) between the states of t = 1.000 and t = 1.001."""
    t = np.arange(STEPS) * T
    e, de = errors(t, scale)
    q_d = np.stack([0.3 * np.sin(t), 0.5 * np.cos(t)], axis=1)
    dq_d = np.stack([0.3 * np.cos(t), -0.5 * np.sin(t)], axis=1)
    ref_layout = reference_layout(2)
    state_layout = controller_state_layout(2, n_parameters=3, n_gains=2)
    bag = BagWriter(path)
    for topic in (topics.JOINT_STATES, topics.REFERENCE, topics.CONTROLLER_STATE,
                  topics.EFFORT_COMMANDS, "/parameter_events"):
        bag.add_topic(topic, TOPIC_TYPES[topic])

    def write(topic, ns, msg):
        bag.write(topic, ns, msg if isinstance(msg, bytes) else serialize_message(msg))

    write("/parameter_events", BASE_NS - 1000, parameter_event("/controller", "new", "kd", 100.0, 0))
    for k in range(STEPS):
        ns = BASE_NS + k * 1_000_000
        js = JointState(name=["x", "phi", "passive"])
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
        js.position = [*(q_d[k] + e[k]), 0.1]
        js.velocity = [*(dq_d[k] + de[k]), 0.0]
        js.effort = [1.0 + t[k], 2.0 - t[k], 0.0]
        for repeat in range(2 if k == 0 else 1):
            write(topics.JOINT_STATES, ns + repeat, js)
        write(topics.REFERENCE, ns + 10, ref_layout.encode(
            {"stamp": t[k], "position": q_d[k], "velocity": dq_d[k], "acceleration": [0.0, 0.0]}))
        if k == 500:  # wrong layout: dropped by the reader
            write(topics.REFERENCE, ns + 11, reference_layout(3).encode(
                {"stamp": t[k], "position": [0] * 3, "velocity": [0] * 3, "acceleration": [0] * 3}))
        a_hat = A_TRUE + (A_0 - A_TRUE) * np.exp(-t[k] / TAU)
        gain = 0.1 + np.array([1.0, 2.0]) * min(t[k], 0.5)
        write(topics.EFFORT_COMMANDS, ns + 20, Float64MultiArray(data=[1.0, 2.0]))
        write(topics.CONTROLLER_STATE, ns + 30, state_layout.encode({
            "stamp": t[k], "position_error": e[k], "velocity_error": de[k],
            "sliding_variable": [0, 0], "effort": [1.0, 2.0], "parameter_estimate": a_hat,
            "gain": gain, "gain_matrix_norm": [], "prediction_error": []}))
        if k == 1000:
            write("/parameter_events", ns + 500,
                  parameter_event("/controller", "changed", "kd", 50.0, 1.0))
    bag.close()


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("bags")
    write_bag(root / "composite", 1.0)
    write_bag(root / "direct", 2.0)
    return root


@pytest.fixture(scope="module")
def summary(bags, tmp_path_factory):
    out = tmp_path_factory.mktemp("analysis")
    rc = analysis.main([
        str(bags / "composite"), str(bags / "direct"), "--out", str(out), "--joints", "x", "phi",
        "--true-parameters", *map(str, A_TRUE), "--windows", "0:1", "1:",
    ])
    assert rc == 0
    return json.loads((out / "summary.json").read_text()), out


def test_reader_drops_the_malformed_and_pairs_repeated_states_once(bags):
    bag = read_bag(bags / "composite")
    js = bag.joint_states()
    ref = bag.arrays(topics.REFERENCE)
    assert js.position.shape == (STEPS + 1, 3) and js.names == ("x", "phi", "passive")
    assert ref.dropped == 1 and ref.t.size == STEPS
    i, j = pair_by_stamp(js.t, ref.t)
    assert i.size == STEPS and np.array_equal(seconds_array_ns(js.t[i]), seconds_array_ns(ref.t[j]))
    plain = bag.arrays(topics.EFFORT_COMMANDS)
    assert plain.layout.fields == (("data", 2),) and plain.fields["data"].shape == (STEPS, 2)
    events = bag.parameter_events()
    assert [(e.kind, e.name, e.value) for e in events] == [("new", "kd", 100.0), ("changed", "kd", 50.0)]
    assert math.isnan(events[0].time) and events[1].time == pytest.approx(1.0, abs=1e-12)


def test_rms_and_max_errors_over_windows(summary, bags):
    s, _ = summary
    run = s["runs"]["composite"]
    assert run["joints"] == ["x", "phi"] and run["samples"] == STEPS
    first, second = run["windows"]
    assert (first["start"], first["end"], second["end"]) == (0.0, 1.0, None)
    assert first["position_error"]["samples"] == 1000 == second["position_error"]["samples"]
    # analytic: phi error 0.005 sin(10 pi t) over five whole periods; x velocity error 0.1
    assert second["position_error"]["rms"][1] == pytest.approx(0.005 / math.sqrt(2), rel=1e-9)
    assert second["position_error"]["max"][1] == pytest.approx(0.005, rel=1e-12)
    assert first["velocity_error"]["rms"][0] == pytest.approx(0.1, rel=1e-9)
    k = np.arange(1000)
    assert first["velocity_error"]["rms"][1] == pytest.approx(
        0.2e-3 * math.sqrt(np.mean(k**2)), rel=1e-9)
    # recomputed from the bag's own data
    bag = read_bag(bags / "composite")
    js, ref = bag.joint_states(), bag.arrays(topics.REFERENCE)
    i, j = pair_by_stamp(js.t, ref.t)
    e = js.position[i][:, :2] - ref.fields["position"][j]
    t = js.t[i]
    for w, (lo, hi) in zip(run["windows"], [(0.0, 1.0), (1.0, np.inf)]):
        sel = (t >= lo) & (t < hi)
        assert w["position_error"]["rms"] == pytest.approx(
            np.sqrt(np.mean(e[sel] ** 2, axis=0)), rel=1e-12)
        assert w["position_error"]["max"] == pytest.approx(np.max(np.abs(e[sel]), axis=0), rel=1e-12)


def test_convergence_times_and_final_estimates(summary):
    s, _ = summary
    assert s["thresholds"] == {"position_error": [1e-3], "estimate_relative_tolerance": 0.02}
    for label, scale in (("composite", 1.0), ("direct", 2.0)):
        run = s["runs"][label]
        # x error 0.02 scale exp(-t/0.2) < 1e-3 from t > 0.2 ln(20 scale); the phi error
        # 0.005 sin(10 pi t) is last >= 1e-3 at 2 - asin(0.2) / (10 pi) before the run ends at 2 s
        x_settle = 0.2 * math.log(20 * scale)
        phi_settle = 2 - math.asin(0.2) / (10 * math.pi)
        assert run["position_error_convergence_time"] == pytest.approx(
            [math.ceil(x_settle / T) * T, math.ceil(phi_settle / T) * T], abs=1e-12)
        est = run["parameter_estimate"]
        t_end = (STEPS - 1) * T
        final = A_TRUE + (A_0 - A_TRUE) * math.exp(-t_end / TAU)
        assert est["final"] == pytest.approx(final, rel=1e-12)
        assert est["error"] == pytest.approx(final - A_TRUE, rel=1e-9)
        settle = TAU * np.log(np.abs(A_0 - A_TRUE) / (0.02 * A_TRUE))
        assert est["convergence_time"] == pytest.approx(np.ceil(settle / T) * T, abs=1e-12)
        # gains rise until t = 0.5 s, then stay
        assert run["gain"] == {"initial": [0.1, 0.1], "final": pytest.approx([0.6, 1.1]),
                               "settled_time": pytest.approx([0.5, 0.5], abs=1e-12)}
        assert run["parameter_changes"] == [{"time": pytest.approx(1.0), "stamp": 1.0,
                                             "node": "/controller", "name": "kd", "value": 50.0,
                                             "kind": "changed"}]
        assert run["initial_parameters"] == {"/controller": {"kd": 100.0}}
        assert run["message_counts"][topics.JOINT_STATES] == STEPS + 1


def test_figures_are_written(summary):
    s, out = summary
    assert s["figures"] == ["position_error.png", "velocity_error.png", "effort.png",
                            "parameter_estimates.png", "gains.png"]
    for name in s["figures"]:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_reference_joints_must_be_named(bags, tmp_path, capsys):
    assert analysis.main([str(bags / "composite"), "--out", str(tmp_path)]) == 1
    assert "name the reference's joints with --joints" in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()


@pytest.mark.processes
def test_analyze_sh(bags, tmp_path):
    out = subprocess.run(
        ["bash", str(ROOT / "scripts/analyze.sh"), str(bags / "direct"), str(tmp_path / "out"),
         "--joints", "x", "phi"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    summary = json.loads((tmp_path / "out/summary.json").read_text())
    assert list(summary["runs"]) == ["direct"]
