"""scripts/topic.sh as a user meets it: Ctrl-C ends every verb quietly with exit code 0 (no
traceback), a topic nobody publishes is said while the tool still waits, ``info`` names a
topic's type and its publisher, ``--help`` answers."""
import queue
import signal
import subprocess
import threading
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64MultiArray

from msgs_schema.testing import rclpy_for_module, spin_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
TOPIC = "/tool_test"
TIMEOUT = 60.0
ros = pytest.fixture(scope="module")(rclpy_for_module)


@pytest.fixture(scope="module")
def publisher(ros):
    """/tool_pub publishing TOPIC at 50 Hz from a thread, and a node that watches the graph."""
    node = rclpy.create_node("tool_pub")
    pub = node.create_publisher(Float64MultiArray, TOPIC, 10)
    node.create_timer(0.02, lambda: pub.publish(Float64MultiArray(data=[1.0, 2.0])))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    watcher = rclpy.create_node("tool_watcher")
    yield watcher
    executor.shutdown()
    thread.join(5)
    watcher.destroy_node()
    node.destroy_node()


class Tool:
    """topic.sh with its stdout and stderr lines read as they come."""

    def __init__(self, *args):
        self.proc = subprocess.Popen([str(ROOT / "scripts/topic.sh"), *args], text=True,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.lines = {"out": queue.Queue(), "err": queue.Queue()}
        self.seen = {"out": [], "err": []}
        for name, stream in (("out", self.proc.stdout), ("err", self.proc.stderr)):
            threading.Thread(target=self._read, args=(stream, self.lines[name]),
                             daemon=True).start()

    @staticmethod
    def _read(stream, lines) -> None:
        for line in stream:
            lines.put(line)
        lines.put(None)

    def wait_line(self, which: str, text: str) -> str:
        """The first line of stdout or stderr that holds ``text`` (fails at TIMEOUT or EOF)."""
        while True:
            try:
                line = self.lines[which].get(timeout=TIMEOUT)
            except queue.Empty:
                pytest.fail(f"no {text!r} on std{which} within {TIMEOUT} s: {self.seen}")
            if line is None:
                pytest.fail(f"std{which} ended without {text!r}: {self.seen}")
            self.seen[which].append(line)
            if text in line:
                return line

    def interrupt(self) -> tuple[int, str]:
        self.proc.send_signal(signal.SIGINT)
        code = self.proc.wait(TIMEOUT)
        rest = []
        while (line := self.lines["err"].get(timeout=TIMEOUT)) is not None:
            rest.append(line)
        return code, "".join(self.seen["err"] + rest)


def _tool_in_graph(watcher) -> None:
    assert spin_until(watcher, lambda: "topic_tool" in watcher.get_node_names(), TIMEOUT), \
        "topic_tool never joined the graph"


@pytest.mark.parametrize("verb", [
    ("echo", TOPIC), ("hz", TOPIC), ("echo", "/nobody"), ("hz", "/nobody"),
    ("list", "--wait", "120"), ("info", "/nobody", "--wait", "120")])
def test_ctrl_c_ends_quietly_with_exit_0(publisher, verb):
    tool = Tool(*verb)
    if verb[0] in ("list", "info"):
        _tool_in_graph(publisher)
    elif verb[1] == TOPIC:
        tool.wait_line("out", "data: [1, 2]" if verb[0] == "echo" else "average rate")
    else:
        tool.wait_line("err", "nobody publishes /nobody (not in the graph); waiting up to 30 s")
    code, err = tool.interrupt()
    assert code == 0, err
    assert "Traceback" not in err and "RCLError" not in err, err


def test_info_names_the_type_and_the_publisher(publisher):
    out = subprocess.run([str(ROOT / "scripts/topic.sh"), "info", TOPIC, "--wait", "30"],
                         capture_output=True, text=True, timeout=TIMEOUT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == [
        "Type: std_msgs/msg/Float64MultiArray", "Publisher count: 1",
        "  /tool_pub (reliable, volatile)", "Subscription count: 0"]
    missing = subprocess.run([str(ROOT / "scripts/topic.sh"), "info", "/nobody"],
                             capture_output=True, text=True, timeout=TIMEOUT)
    assert missing.returncode == 1 and "unknown topic /nobody" in missing.stderr


def test_help_answers():
    out = subprocess.run([str(ROOT / "scripts/topic.sh"), "--help"], capture_output=True,
                         text=True, timeout=TIMEOUT)
    assert out.returncode == 0 and "list | info TOPIC | echo TOPIC" in out.stdout
    assert "unknown command" not in out.stderr
