"""runtime.run_node on a signal: SIGINT or SIGTERM while a callback publishes ends the spin loop
after that callback, and the process exits 0 without an error (rclpy's own handler shut the
context down inside the callback: its next publish failed and was logged FATAL)."""
import signal
import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

BUSY_NODE = """
import sys, time
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from msgs_schema.runtime import run_node

class BusyPublisher(Node):
    def __init__(self):
        super().__init__("busy_publisher")
        self.pub = self.create_publisher(Float64MultiArray, "/busy", 10)
        self.create_timer(0.01, self.publish_for_a_while)
        self.calls = 0

    def publish_for_a_while(self):
        self.calls += 1
        print(f"in callback {self.calls}", flush=True)
        end = time.monotonic() + 3.0  # the test's signal comes within it, even on a loaded machine
        while time.monotonic() < end:
            self.pub.publish(Float64MultiArray(data=[1.0]))
        print(f"callback {self.calls} done", flush=True)

sys.exit(run_node(BusyPublisher))
"""


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_publishing_callback_ends_the_loop_cleanly(signum):
    from msgs_schema.testing import require_isolated_network
    require_isolated_network()
    proc = subprocess.Popen([sys.executable, "-c", BUSY_NODE], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        # the child's first line: its first callback has begun (EOF, "", if it died first)
        lines = [proc.stdout.readline()]
        assert lines[0].startswith("in callback 1"), lines + [proc.stdout.read()]
        proc.send_signal(signum)  # while the callback publishes
        out, _ = proc.communicate(timeout=60)
    finally:
        proc.kill()
    lines += out.splitlines()
    assert proc.returncode == 0, lines
    assert "callback 1 done" in lines  # the callback ran to its end ...
    assert not any(line.startswith("in callback 2") for line in lines)  # ... and was the last
    for error in ("FATAL", "Traceback", "context is invalid"):
        assert not any(error in line for line in lines), lines
