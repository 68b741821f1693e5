"""sim_status on a terminal: a progress bar redrawn in place (carriage returns) from the plant's
/plant/status stamps, ending at 100 % when the stamp reaches the duration."""
import os
import pty
import select
import subprocess
import time

import pytest

from msgs_schema import qos, topics
from msgs_schema.layouts import PLANT_STATUS_LAYOUT
from msgs_schema.testing import executable, rclpy_for_module, spin_until

pytestmark = pytest.mark.ros
ros = pytest.fixture(scope="module")(rclpy_for_module)
TIMEOUT = 60.0


def status(stamp):
    return PLANT_STATUS_LAYOUT.encode({"stamp": stamp, "steps": stamp * 1000, "dropped_commands": 0,
                                       "clipped_commands": 0, "watchdog_timeouts": 0,
                                       "watchdog_active": 0, "reannounced": 0, "divergences": 0,
                                       "paused": 0})


def read_ready(fd, wait):
    """What the terminal has for us within ``wait`` s (b"" once the writer has gone: EIO)."""
    if not select.select([fd], [], [], wait)[0]:
        return b""
    try:
        return os.read(fd, 4096)
    except OSError:
        return b""


def test_bar_on_a_terminal_up_to_the_end(ros):
    import rclpy
    from std_msgs.msg import Float64MultiArray

    node = rclpy.create_node("fake_plant")
    pub = node.create_publisher(Float64MultiArray, topics.PLANT_STATUS, qos.LOOP)
    leader, follower = pty.openpty()
    proc = subprocess.Popen([str(executable("adaptive_control_ros", "sim_status")), "--duration", "2.0",
                             "--label", "case", "--interval", "0.2"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=follower)
    # the test keeps its own end of the terminal open until it has read everything: once every
    # slave end is closed, Linux may answer the master's read with EIO before the last output
    # (the final 100 % line was seen lost that way under load)
    text = b""
    try:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, TIMEOUT), "no subscriber"
        # a quarter first, until the bar shows it (a condition: under load every status could
        # otherwise come between two redraws), then the end
        deadline = time.monotonic() + TIMEOUT
        while b"(25 %)" not in text and time.monotonic() < deadline:
            pub.publish(status(0.5))
            text += read_ready(leader, 0.3)
        while proc.poll() is None and time.monotonic() < deadline:
            pub.publish(status(2.0))
            text += read_ready(leader, 0.3)
        assert proc.wait(TIMEOUT) == 0, text
        deadline = time.monotonic() + TIMEOUT
        while b"(100 %)" not in text and time.monotonic() < deadline:
            text += read_ready(leader, 0.2)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        os.close(follower)
        os.close(leader)
        node.destroy_node()
    lines = [part for part in text.decode().split("\r") if part.strip()]
    assert len(lines) >= 2, text  # redrawn in place, not one line after the other
    assert "[" + "#" * 24 + "]" in lines[-1] and "2.000/2.000 s sim (100 %)" in lines[-1], lines
    assert any("(25 %)" in line or "(50 %)" in line or "(75 %)" in line for line in lines), lines
