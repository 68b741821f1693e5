"""plant_node's ``viewer`` parameter: under Xvfb a MuJoCo window whose screenshot shows the
TR-robot (its orange rod and red payload on the black screen); with no DISPLAY a warning in the
log and the states keep coming as commands answer them."""
import os
import shutil
import subprocess

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, topics
from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until

pytestmark = pytest.mark.ros
ros = pytest.fixture(scope="module")(rclpy_for_module)
TIMEOUT = 90.0
PLANT_ARGS = ["--ros-args", "-p", "model:=tr_robot", "-p", "viewer:=true",
              "-p", "initial_position:=[0.0, 0.5]"]


def payload_and_rod_pixels(image: np.ndarray) -> tuple[int, int]:
    """Pixels of the payload's red (0.85, 0.1, 0.1) and the rod's orange (0.95, 0.55, 0.1)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    red = (r > 120) & (g < 60) & (b < 60)
    orange = (r > 150) & (g > 70) & (g < 170) & (b < 60)
    return int(red.sum()), int(orange.sum())


@pytest.fixture
def xvfb(tmp_path):
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (Debian package xvfb; scripts/setup.sh installs it "
                    "when run as root with apt-get)")
    read, write = os.pipe()
    log = open(tmp_path / "xvfb.log", "w")
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "640x480x24",
                             "-nolisten", "tcp"], pass_fds=(write,), stderr=log)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()  # Xvfb writes its display number once it is ready
    try:
        assert number, "Xvfb did not report a display number"
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(10)
        log.close()


def test_viewer_window_under_xvfb_shows_the_robot(ros, xvfb, tmp_path, monkeypatch):
    import time

    from PIL import ImageGrab

    before = np.asarray(ImageGrab.grab(xdisplay=xvfb).convert("RGB"))
    assert payload_and_rod_pixels(before) == (0, 0)
    monkeypatch.setenv("DISPLAY", xvfb)
    log = tmp_path / "plant.log"
    with NodeProcess("plant_sim_ros", "plant_node", PLANT_ARGS, log=log) as plant:
        # the plant publishes state 0 and re-announces it each second: each publish syncs
        deadline = time.monotonic() + TIMEOUT
        red = orange = 0
        while time.monotonic() < deadline and plant.proc.poll() is None:
            shot = np.asarray(ImageGrab.grab(xdisplay=xvfb).convert("RGB"))
            red, orange = payload_and_rod_pixels(shot)
            if red > 50 and orange > 50:
                break
            time.sleep(0.5)
        assert plant.proc.poll() is None, log.read_text() + (tmp_path / "xvfb.log").read_text()
        assert plant.stop() == 0, log.read_text()  # SIGINT closes the window and exits cleanly
    assert red > 50 and orange > 50, (red, orange, log.read_text(), (tmp_path / "xvfb.log").read_text())
    assert "no viewer" not in log.read_text() and "cannot open" not in log.read_text()


def test_without_display_the_plant_warns_and_runs_on(ros, tmp_path, monkeypatch):
    import rclpy

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    node = rclpy.create_node("viewer_commander")
    stamps = []
    pub = node.create_publisher(Float64MultiArray, topics.EFFORT_COMMANDS, qos.LOOP)

    def on_state(msg):
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if not stamps or stamp > stamps[-1]:
            stamps.append(stamp)
            pub.publish(Float64MultiArray(data=[1.0, 0.0]))

    node.create_subscription(JointState, topics.JOINT_STATES, on_state, qos.LOOP)
    log = tmp_path / "plant.log"
    with NodeProcess("plant_sim_ros", "plant_node", PLANT_ARGS, log=log) as plant:
        reached = spin_until(node, lambda: len(stamps) > 200, TIMEOUT)
        assert plant.stop() == 0
    node.destroy_node()
    text = log.read_text()
    assert reached, f"states stopped at {len(stamps)}: {text}"
    assert stamps[:201] == [k * 1_000_000 for k in range(201)]
    assert "no display (DISPLAY is not set): no viewer window, the plant runs on" in text
