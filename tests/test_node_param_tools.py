"""scripts/node.sh list|info and scripts/param.sh dump|set on a running controller: the dump is
a params file that starts the node again with the same parameters (dump, restart from the dump,
dump again: the same text), and a set of the wrong type says what the parameter takes (of a
read-only one, that it is given at start-up)."""
import signal
import subprocess
from pathlib import Path

import pytest
import rclpy

from msgs_schema import topics
from msgs_schema.testing import rclpy_for_module, spin_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
COMPOSITE = str(ROOT / "adaptive_control_ros/config/tr_composite.yaml")
TIMEOUT = 120
ros = pytest.fixture(scope="module")(rclpy_for_module)


@pytest.fixture(scope="module")
def watcher(ros):
    node = rclpy.create_node("tools_watcher")
    yield node
    node.destroy_node()


def _script(*args, check=True) -> subprocess.CompletedProcess:
    out = subprocess.run([str(ROOT / "scripts" / args[0]), *args[1:]], capture_output=True,
                         text=True, timeout=TIMEOUT)
    if check:
        assert out.returncode == 0, (args, out.stdout, out.stderr)
    return out


class Controller:
    """controller_node started with ``args``, stopped with SIGINT; ``ready`` once its command
    publisher is in the graph (its last endpoint: the node is built)."""

    def __init__(self, watcher, log: Path, *args):
        self.watcher = watcher
        self.proc = subprocess.Popen([str(ROOT / "scripts/ros2run.sh"), "adaptive_control_ros",
                                      "controller_node", "--ros-args", *args],
                                     stdout=log.open("w"), stderr=subprocess.STDOUT)
        self.log = log

    def __enter__(self):
        def ready():
            return any(p.node_name == "controller" for p in
                       self.watcher.get_publishers_info_by_topic(topics.CONTROLLER_STATE))
        assert spin_until(self.watcher, ready, TIMEOUT), self.log.read_text()
        return self

    def __exit__(self, *exc):
        self.proc.send_signal(signal.SIGINT)
        assert self.proc.wait(TIMEOUT) == 0, self.log.read_text()
        # gone from the graph before the next one starts
        assert spin_until(self.watcher,
                          lambda: "controller" not in self.watcher.get_node_names(), TIMEOUT)


def test_node_list_and_info(watcher, tmp_path):
    with Controller(watcher, tmp_path / "c.log", "--params-file", COMPOSITE):
        assert "/controller" in _script("node.sh", "list", "--wait", "2").stdout.split()
        info = _script("node.sh", "info", "/controller").stdout
        subscribers = info[info.index("Subscribers:"):info.index("Publishers:")]
        publishers = info[info.index("Publishers:"):info.index("Service Servers:")]
        assert "/joint_states: sensor_msgs/msg/JointState" in subscribers
        assert "/reference: std_msgs/msg/Float64MultiArray" in subscribers
        assert "/effort_controller/commands: std_msgs/msg/Float64MultiArray" in publishers
        assert "/controller/set_parameters: rcl_interfaces/srv/SetParameters" in info
    missing = _script("node.sh", "info", "/nobody", "--wait", "1", check=False)
    assert missing.returncode == 1 and "no node /nobody within 1 s" in missing.stderr


def test_dump_restarts_the_node_with_the_same_parameters(watcher, tmp_path):
    dump = tmp_path / "controller.yaml"
    with Controller(watcher, tmp_path / "first.log", "--params-file", COMPOSITE,
                    "-p", "kd:=[70.0, 80.0]", "-p", "lam:=5"):
        dump.write_text(_script("param.sh", "dump", "/controller").stdout)
        wrong = _script("param.sh", "set", "/controller", "kd", "fast", check=False)
        assert wrong.returncode == 1
        assert "kd takes a double array: KD: feedback gain on s, per joint or one for all" \
            in wrong.stdout
        fixed = _script("param.sh", "set", "/controller", "controller", "direct", check=False)
        assert fixed.returncode == 1 and fixed.stdout.splitlines()[1:] == [
            "  controller is fixed for the node's life: give it at start-up "
            "(--ros-args -p controller:=VALUE)"]
    first = dump.read_text()
    assert first.startswith("/controller:\n  ros__parameters:\n")
    assert "    kd: [70.0, 80.0]\n" in first and "    lam: [5.0]\n" in first
    with Controller(watcher, tmp_path / "second.log", "--params-file", str(dump)) as second:
        again = _script("param.sh", "dump", "/controller").stdout
    assert again == first
    assert "WARN" not in second.log.read_text()
