"""~/reset_gains of controller_node (issue 5): Choi's auto-tuned K^ grows while |s_i| is outside
the non-tuning region and the std_srvs/Trigger service puts it back to K^(0)."""
from pathlib import Path

import numpy as np
import pytest
import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from msgs_schema import qos, topics
from msgs_schema.layouts import controller_state_layout, reference_layout
from msgs_schema.parameter_calls import call_again
from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until

CONFIG = Path(__file__).resolve().parents[2] / "adaptive_control_ros" / "config" / "arm3_autotuning_pid.yaml"
pytestmark = pytest.mark.ros
ros = pytest.fixture(scope="module")(rclpy_for_module)


def test_reset_gains_service_restores_the_initial_gain(ros, tmp_path):
    node = rclpy.create_node("reset_gains_test")
    states = []
    layout = controller_state_layout(3, 0, 3)
    node.create_subscription(Float64MultiArray, topics.CONTROLLER_STATE,
                             lambda m: states.append(layout.decode(m)), qos.LOOP)
    joints = node.create_publisher(JointState, topics.JOINT_STATES, qos.LOOP)
    refs = node.create_publisher(Float64MultiArray, topics.REFERENCE, qos.LOOP)
    encode = reference_layout(3).encode
    try:
        with NodeProcess("adaptive_control_ros", "controller_node",
                         ["--ros-args", "--params-file", str(CONFIG)], log=tmp_path / "c.log"):
            client = node.create_client(Trigger, "/controller/reset_gains")
            assert client.wait_for_service(timeout_sec=60), (tmp_path / "c.log").read_text()
            assert spin_until(node, lambda: joints.get_subscription_count() > 0
                              and refs.get_subscription_count() > 0, 30)

            def step(k):  # a 0.1 rad error on every joint: |s| = Kp |e| = 2 > 0.4, K^ tunes
                t = 0 + (k * 1_000_000) * 1e-9  # as msgs_schema.layouts.stamp_seconds
                refs.publish(encode({"stamp": t, "position": [0.1] * 3, "velocity": [0.0] * 3,
                                     "acceleration": [0.0] * 3}))
                msg = JointState(name=["q1", "q2", "q3"], position=[0.0] * 3, velocity=[0.0] * 3,
                                 effort=[0.0] * 3)
                msg.header.stamp.sec, msg.header.stamp.nanosec = 0, k * 1_000_000
                joints.publish(msg)
                assert spin_until(node, lambda: len(states) == k + 1, 10)

            for k in range(20):
                step(k)
            tuned = states[-1]["gain"]
            assert np.all(tuned > 0.1 + 1.0)  # K^' = Gamma s^2 = 3000 * 4 per second
            # sent again if its answer is lost (a second reset before the next step changes
            # nothing)
            answer = call_again(node, lambda: client.call_async(Trigger.Request()), 60,
                                "reset_gains")
            assert answer.success
            step(20)
            # reset to K^(0) = 0.1, then one tuning step Gamma s^2 T with s = Kp e + KI int(e)
            # below 2.3 here: at most 3000 * 2.3^2 * 1e-3 = 15.9 above K^(0)
            after = states[-1]["gain"]
            assert np.all(after < tuned) and np.all(after <= 0.1 + 3000 * 2.3**2 * 1e-3)
    finally:
        node.destroy_node()
