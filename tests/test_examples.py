"""Each script of examples/ runs as a user runs it (python examples/NAME.py ARGS from the
repository's root) and prints what its docstring says, with the numbers of the run."""
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.processes


def example(name, *args) -> str:
    run = subprocess.run([sys.executable, f"examples/{name}.py", *map(str, args)], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout


def numbers(line: str) -> np.ndarray:
    values = re.findall(r"-?\d+\.?\d*(?:e[-+]?\d+)?", line.split(":", 1)[1])
    return np.array([float(v) for v in values])


def test_run_a_law_tracks_the_circle_and_its_estimate_reaches_the_mjcf_parameters():
    out = dict(line.split(":", 1) for line in example("run_a_law", "--duration", 2).splitlines()
               if ":" in line)
    start, end, true = (numbers(":" + out[k]) for k in ("a^ at the start", "a^ at the end",
                                                        "a of the MJCF"))
    np.testing.assert_array_equal(start, [3.0, 2.0, 2.0])  # tr_composite.yaml's a0
    np.testing.assert_allclose(true, [5.0, 2.5, 2.3333], rtol=1e-4)
    assert np.all(np.abs(end - true) / true < 0.02)  # from 40 % off to within 2 % in 2 s
    rms = numbers(":" + out["RMS error over the last second [x (m), phi (rad)]"])
    assert rms.shape == (2,) and np.all(rms < 1e-4)


def test_sweep_a_gain_a_larger_kd_tracks_x_closer_with_more_effort():
    rows = [numbers(":" + line) for line in
            example("sweep_a_gain", "--kd", 25, 100, 200, "--duration", 1).splitlines()[1:]]
    kd, rms_x, effort_x = (np.array([r[k] for r in rows]) for k in (0, 1, 3))
    np.testing.assert_array_equal(kd, [25, 100, 200])
    assert np.all(np.diff(rms_x) < 0) and np.all(np.diff(effort_x) > 0)


def test_read_a_bag_pairs_states_and_references_as_the_run_had_them(tmp_path):
    """A bag written as bag_recorder writes it, from an in-process run of 0.5 s."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from adaptive_control_ros.recording.bag_recorder import BagWriter
    from msgs_schema import topics
    from msgs_schema.layouts import reference_layout
    from msgs_schema.topics import TOPIC_TYPES

    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from run_a_law import run
    finally:
        sys.path.remove(str(ROOT / "examples"))
    _, log = run("composite", 0.5)
    bag = BagWriter(tmp_path / "bag")
    for topic in (topics.JOINT_STATES, topics.REFERENCE):
        bag.add_topic(topic, TOPIC_TYPES[topic])
    encode = reference_layout(2).encode
    for k, t in enumerate(log.t):
        ns = 1_000_000 * k
        state = JointState(name=["x", "phi"], position=log.q[k].tolist(),
                           velocity=log.dq[k].tolist(), effort=log.effort[k].tolist())
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        bag.write(topics.JOINT_STATES, ns, serialize_message(state))
        bag.write(topics.REFERENCE, ns + 1, serialize_message(encode(
            {"stamp": t, "position": log.q_d[k], "velocity": log.dq_d[k],
             "acceleration": [0.0, 0.0]})))
    bag.close()
    out = example("read_a_bag", tmp_path / "bag")
    assert "/joint_states: 500 messages" in out and "/reference: 500 messages" in out
    assert "500 states paired with their reference, t = 0 .. 0.499 s" in out
    rms = np.sqrt(np.mean(log.position_error ** 2, axis=0))
    (line,) = [line for line in out.splitlines() if line.startswith("RMS")]
    assert line.startswith("RMS of q - q_d per joint: x ") and ", phi " in line
    np.testing.assert_allclose(numbers(line.replace("phi", "")), rms, rtol=1e-8)


def test_plot_a_run_writes_the_figure(tmp_path):
    out = example("plot_a_run", tmp_path / "run.png", "--duration", 0.5)
    assert out.strip() == f"{tmp_path / 'run.png'}: 500 samples"
    with Image.open(tmp_path / "run.png") as figure:
        assert figure.format == "PNG" and figure.size == (640, 640)  # 8 x 8 in at 80 dpi
