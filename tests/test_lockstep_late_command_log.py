"""A late command in lockstep is told as what it is: the plant logs at INFO that the command is
late, that it waits at its sim time and that no step is lost, then that the late command came;
no WARN. The next state follows the held one by exactly one period: nothing was lost."""
import re
import time
from pathlib import Path

import pytest
import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, topics
from msgs_schema.lockstep import time_msg_ns
from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
PLANT_CONFIG = ROOT / "plant_sim_ros/config/tr_robot.yaml"
PERIOD_NS = 1_000_000
ANSWERED = 20
TIMEOUT = 90
ros = pytest.fixture(scope="module")(rclpy_for_module)


def _log_has(log: Path, pattern: str):
    return lambda: re.search(pattern, log.read_text(), re.M) is not None


def test_a_late_command_is_info_and_loses_nothing(ros, tmp_path):
    node = rclpy.create_node("late_commander")
    stamps = []
    node.create_subscription(JointState, topics.JOINT_STATES,
                             lambda m: stamps.append(time_msg_ns(m.header.stamp)), qos.LOOP)
    commands = node.create_publisher(Float64MultiArray, topics.EFFORT_COMMANDS, qos.LOOP)
    log = tmp_path / "plant.log"
    plant = NodeProcess("plant_sim_ros", "plant_node",
                        ["--ros-args", "--params-file", str(PLANT_CONFIG),
                         "-p", "wait_for_subscribers:=1", "-p", "command_timeout:=0.3"], log=log)
    try:
        with plant:
            answered = 0
            while answered < ANSWERED:  # answer each new state with a zero effort
                assert spin_until(node, lambda: len(set(stamps)) > answered, TIMEOUT), \
                    log.read_text()
                answered = len(set(stamps))
                commands.publish(Float64MultiArray(data=[0.0, 0.0]))
            # the last command answered the newest state: the plant publishes the next one
            # and holds it, unanswered
            held = max(stamps) + PERIOD_NS
            assert spin_until(node, lambda: max(stamps) == held, TIMEOUT), log.read_text()
            assert spin_until(node, _log_has(log, r"command late \(none for 0\.3 s\): lockstep "
                                                  r"waits at sim time [\d.]+ s; no step is lost"),
                              TIMEOUT), log.read_text()
            assert max(stamps) == held
            commands.publish(Float64MultiArray(data=[0.0, 0.0]))
            assert spin_until(node, lambda: max(stamps) > held, TIMEOUT), log.read_text()
            assert spin_until(node, _log_has(log, "the late command came: lockstep goes on"),
                              TIMEOUT)
            assert min(s for s in stamps if s > held) == held + PERIOD_NS
    finally:
        node.destroy_node()
    text = log.read_text()
    late = [line for line in text.splitlines() if "command late" in line]
    assert late and all(line.startswith("[INFO]") for line in late), late
    assert "[WARN]" not in text, text
