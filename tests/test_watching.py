"""Watching a run (docs/watching.md), on one short TR-robot case of scripts/experiments/lib.sh:
while it runs, ``topic.sh echo /controller/state --once`` prints one message by its labels (the
values equal the bag's message of that stamp), the case prints plain status lines, and
``topic.sh hz /joint_states`` reports the rate of the states it received over its window;
afterwards ``bag.sh info`` lists its topics with their counts, ``bag.sh play`` publishes every
state again, taking no less than the recorded span (``topic.sh hz`` receives them all; Ctrl-C
ends it with exit 0), and ``render.sh`` makes a video with duration x fps frames whose first
frame is a direct MuJoCo render of the bag's first state and in which the payload moves."""
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from adaptive_control_ros.recording.bag_reader import read_bag, seconds_array_ns
from msgs_schema import topics
from msgs_schema.testing import require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
DURATION = 1.0
HZ_COUNT = 600
"""States the hz tool's rate is taken over while the case runs."""
FPS = 10
SIZE = (320, 240)
TIMEOUT = 240

SCRIPT = """#!/usr/bin/env bash
source "{root}/scripts/experiments/lib.sh"
experiment_init watching --out "{out}" --no-isolation
PLANT=(--params-file "$CONFIG_PLANT/tr_robot.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
CONTROLLER=(--params-file "$CONFIG_CTRL/tr_composite.yaml")
run_case composite {duration}
"""


def _finish(proc: subprocess.Popen, what: str, timeout: float) -> str:
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        pytest.fail(f"{what} did not finish within {timeout} s: {out}")
    assert proc.returncode == 0, f"{what} exited {proc.returncode}: {out}"
    return out


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The case's bag and what the topic tools printed while it ran."""
    require_isolated_network()
    out = tmp_path_factory.mktemp("watching") / "out"
    script = out.parent / "case.sh"
    script.write_text(SCRIPT.format(root=ROOT, out=out, duration=DURATION))
    case = subprocess.Popen(["bash", str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    plant_log = out / "composite" / "logs" / "plant.log"
    deadline = time.monotonic() + TIMEOUT
    # the tools start with the plant, so that they are no subscriber the start gate counts
    while not plant_log.exists() and case.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert plant_log.exists(), "the case never started its plant: " + (case.communicate()[0] or "")
    # stdout only: a tool started before the loop says on stderr that nobody publishes yet
    tool = lambda *a: _script("topic.sh", *a, stderr=subprocess.DEVNULL)  # noqa: E731
    echo = tool("echo", topics.CONTROLLER_STATE, "--once", "--wait", "120")
    hz = tool("hz", topics.JOINT_STATES, "--count", str(HZ_COUNT), "--wait", "120")
    echoed = _finish(echo, "topic.sh echo", TIMEOUT)
    rate = _finish(hz, "topic.sh hz", TIMEOUT)
    case_output = _finish(case, "the case", TIMEOUT)
    return {"bag": out / "composite" / "bag", "echo": echoed, "hz": rate, "dir": out.parent,
            "case": case_output}


def test_case_prints_plain_status_lines_up_to_its_end(run):
    lines = re.findall(r"^composite  ([\d.]+)/([\d.]+) s sim \((\d+) %\)  RTF (\S+)  ETA (.+)$",
                       run["case"], re.M)
    assert lines, run["case"]
    sim, duration, percent, rtf, _ = lines[-1]
    assert (float(sim), float(duration), percent) == (DURATION, DURATION, "100"), run["case"]
    assert "[#" not in run["case"]  # no bar when stderr is no terminal


def test_echo_prints_one_controller_state_by_its_labels(run):
    printed = dict(re.findall(r"^(\w+): (.*)$", run["echo"], re.M))
    assert run["echo"].count("---") == 1, run["echo"]
    series = read_bag(run["bag"]).arrays(topics.CONTROLLER_STATE)
    assert list(printed) == [label for label, _ in series.layout.fields], run["echo"]
    stamp = float(printed["stamp"].strip("[]"))
    (row,) = np.flatnonzero(seconds_array_ns(series.t) == seconds_array_ns(np.array([stamp])))
    for label, _ in series.layout.fields:
        values = [float(v) for v in printed[label].strip("[]").split(",") if v.strip()]
        np.testing.assert_allclose(values, series.fields[label][row], rtol=1e-8, atol=1e-300,
                                   err_msg=label)
    assert len(printed["parameter_estimate"].split(",")) == 3  # the composite law's a^


def test_hz_reports_the_rate_of_its_receive_times_over_the_window(run):
    """hz's rate is (window - 1) over the span of its own receive times (to the 1 mHz it prints),
    the window full, and its receive times lie within the run (the bag's first and last receive
    times, give or take the two receivers' delivery lag). The bag's rate over the same span is
    printed beside it, not judged: two receivers' lags differ under load."""
    reports = re.findall(r"average rate: ([\d.]+) Hz\n.*window: (\d+)\n\treceived: (\d+) \.\. (\d+) ns",
                         run["hz"])
    assert reports, run["hz"]
    rate, window, first, last = reports[-1]
    first, last = int(first), int(last)
    assert int(window) == HZ_COUNT
    # the rate is printed to 1 mHz
    assert float(rate) == pytest.approx((HZ_COUNT - 1) / ((last - first) * 1e-9), abs=6e-4)
    log_time = read_bag(run["bag"]).joint_states().log_time
    lag = 10 * 10**9  # ns: far more than any delivery lag, far less than a wall clock's offset
    assert log_time[0] - lag < first < last < log_time[-1] + lag, (first, last, log_time[[0, -1]])
    inside = log_time[(log_time >= first - 1_000_000) & (log_time <= last + 1_000_000)]
    bag_rate = (inside.size - 1) / ((inside[-1] - inside[0]) * 1e-9)
    print(f"hz: {float(rate):.1f} Hz, the bag's receive times: {bag_rate:.1f} Hz over "
          f"{inside.size} states")


def _script(name, *args, stderr=subprocess.STDOUT) -> subprocess.Popen:
    return subprocess.Popen([str(ROOT / "scripts" / name), *map(str, args)], text=True,
                            stdout=subprocess.PIPE, stderr=stderr)


def test_bag_info_lists_every_topic_with_its_count(run):
    info = _finish(_script("bag.sh", "info", run["bag"]), "bag.sh info", TIMEOUT)
    bag = read_bag(run["bag"])
    states = bag.joint_states()
    assert f"Sim time:          0.000000 .. {DURATION:.6f} s (/joint_states stamps)" in info
    listed = dict(re.findall(r"^  (\S+) \| \S+ \| (\d+) messages", info, re.M))
    assert int(listed[topics.JOINT_STATES]) == states.t.size
    assert int(listed[topics.CONTROLLER_STATE]) == bag.arrays(topics.CONTROLLER_STATE).t.size
    assert sum(map(int, listed.values())) == int(re.search(r"^Messages: +(\d+)$", info, re.M)[1])


def test_bag_play_sends_every_state_no_faster_than_recorded(run):
    """The run's joint states played back (rate 1) to topic.sh hz: hz receives all of them, and
    the player took at least the recorded span (its schedule is absolute: message i goes at
    start + t_i, never before; the pacing itself is tested on a fake clock in
    test_bag_play_schedule.py). The rate hz reports is printed, not judged: a receiver's first
    delivery may lag under load and shorten its window (1630 Hz measured for 1413 recorded)."""
    log_time = read_bag(run["bag"]).joint_states().log_time
    recorded_span = (log_time[-1] - log_time[0]) * 1e-9
    hz = _script("topic.sh", "hz", topics.JOINT_STATES, "--count", log_time.size, "--wait", 120)
    play = _script("bag.sh", "play", run["bag"], "--topics", topics.JOINT_STATES,
                   "--wait-for-subscribers", 1)
    played = _finish(play, "bag.sh play", TIMEOUT)
    sent = re.search(r"bag_tool: played (\d+) messages in ([\d.]+) s", played)
    assert sent, played
    assert int(sent[1]) == log_time.size
    assert float(sent[2]) >= recorded_span - 5e-4, (sent[2], recorded_span)  # printed to 1 ms
    reports = re.findall(r"average rate: ([\d.]+) Hz\n.*window: (\d+)",
                         _finish(hz, "topic.sh hz", TIMEOUT))
    rate, window = reports[-1]
    print(f"hz of the played bag: {float(rate):.1f} Hz; recorded: "
          f"{(log_time.size - 1) / recorded_span:.1f} Hz; played in {sent[2]} s of "
          f"{recorded_span:.3f}")
    assert int(window) == log_time.size


def test_bag_play_ctrl_c_ends_quietly(run):
    import signal

    play = _script("bag.sh", "play", run["bag"], "--rate", "0.01", stderr=subprocess.PIPE)
    assert play.stdout.readline().startswith(f"bag_tool: playing {run['bag']} at rate 0.01")
    play.send_signal(signal.SIGINT)
    out, err = play.communicate(timeout=TIMEOUT)
    assert play.returncode == 0 and "stopped after" in out and err == "", (out, err)


def _render(run, out, *args):
    done = subprocess.run([str(ROOT / "scripts" / "render.sh"), str(run["bag"]), str(out), *args],
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def red_centroid(frame: np.ndarray) -> np.ndarray:
    """Mean pixel of the payload's red (0.85, 0.1, 0.1)."""
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    ys, xs = np.nonzero((r > 120) & (g < 70) & (b < 70))
    assert xs.size > 20, "no payload in the frame"
    return np.array([xs.mean(), ys.mean()])


DIRECT = """
import os, sys
os.environ["MUJOCO_GL"] = "egl"
import mujoco, numpy as np
from adaptive_control_ros.recording.bag_reader import read_bag
from adaptive_control_ros.watching import render
from msgs_schema.robot_descriptions import model_path
bag, out = sys.argv[1], sys.argv[2]
js = read_bag(bag).joint_states()
first = np.argmin(js.t)  # the first stamp, as received first
model = mujoco.MjModel.from_xml_path(str(model_path("tr_robot")))
data = mujoco.MjData(model)
for name, q in zip(js.names, js.position[first]):
    data.qpos[model.joint(name).qposadr[0]] = q
mujoco.mj_forward(model, data)
renderer = mujoco.Renderer(model, height={h}, width={w})
renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
camera = render.RunRenderer(render.recording_from_bag(bag), {w}, {h}).camera
renderer.update_scene(data, camera=camera)
direct = renderer.render()
recording = render.recording_from_bag(bag)
first_frame = next(render.frames(recording, {fps}, {w}, {h}, paths=False))
np.savez(out, direct=direct, first_frame=first_frame,
         with_paths=next(render.frames(recording, {fps}, {w}, {h})))
"""


def test_render_mp4_frames_first_frame_and_moving_payload(run):
    import imageio_ffmpeg

    video = run["dir"] / "run.mp4"
    printed = _render(run, video, "--fps", str(FPS), "--size", f"{SIZE[0]}x{SIZE[1]}")
    duration = float(np.ptp(read_bag(run["bag"]).joint_states().t))
    assert duration == pytest.approx(DURATION)
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = reader.__next__()
    assert tuple(meta["size"]) == SIZE and meta["fps"] == FPS
    decoded = [np.frombuffer(f, np.uint8).reshape(SIZE[1], SIZE[0], 3) for f in reader]
    assert len(decoded) == round(duration * FPS) == 10, printed
    # first frame against MuJoCo's own render of the bag's first state (exact, before the
    # lossy H.264 encoding), and the encoded frame close to the rendered one
    arrays = run["dir"] / "direct.npz"
    done = subprocess.run([sys.executable, "-c", DIRECT.format(w=SIZE[0], h=SIZE[1], fps=FPS),
                           str(run["bag"]), str(arrays)], capture_output=True, text=True,
                          timeout=TIMEOUT, env={**os.environ, "MUJOCO_GL": "egl"})
    assert done.returncode == 0, done.stderr
    images = np.load(arrays)
    np.testing.assert_array_equal(images["first_frame"], images["direct"])
    assert np.mean(np.abs(decoded[0].astype(int) - images["with_paths"].astype(int))) < 3.0
    assert not np.array_equal(images["with_paths"], images["first_frame"])  # the paths drawn
    moved = np.linalg.norm(red_centroid(decoded[-1]) - red_centroid(decoded[0]))
    assert moved > 10, f"the payload moved {moved:.1f} pixels"


def test_render_shows_frames_and_eta_on_a_terminal(run, tmp_path):
    """stderr a terminal (a pty): the progress line reaches the last frame; stdout stays the
    one summary line."""
    import pty

    master, slave = pty.openpty()
    done = subprocess.run([str(ROOT / "scripts" / "render.sh"), str(run["bag"]),
                           str(tmp_path / "run.gif"), "--fps", "5", "--size", "64x48"],
                          stdout=subprocess.PIPE, stderr=slave, text=True, timeout=TIMEOUT)
    os.close(slave)
    shown = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # the pty is closed once the process and our slave end are gone
            break
        if not chunk:
            break
        shown += chunk
    os.close(master)
    assert done.returncode == 0, shown
    frames = round(DURATION * 5)
    assert f"render: {frames}/{frames} frames (100 %)  ETA 0 s".encode() in shown, shown
    assert done.stdout.count("\n") == 1 and f"{frames} frames at 5 fps" in done.stdout


def test_render_gif_and_refusals_that_lose_nothing(run, tmp_path):
    from PIL import Image

    gif = tmp_path / "run.gif"
    _render(run, gif, "--fps", "3", "--size", "160x120")
    with Image.open(gif) as image:
        assert image.n_frames == round(DURATION * 3) and image.size == (160, 120)
    bad = subprocess.run([str(ROOT / "scripts" / "render.sh"), str(run["bag"]), str(tmp_path / "x.avi")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "must end in .mp4 or .gif" in bad.stderr
    before = gif.read_bytes()  # a failed render leaves the existing video as it was
    bad = subprocess.run([str(ROOT / "scripts" / "render.sh"), str(run["bag"]), str(gif),
                          "--model", "arm3"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "has joints ['q1', 'q2', 'q3'] that the bag's" in bad.stderr
    assert gif.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]
