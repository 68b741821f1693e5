"""The in-process runner and the lockstep ROS graph run the same experiment to 1e-12 (issue 8).

The experiment: TR-robot (plant_sim_ros/config/tr_robot.yaml), composite adaptive control
(adaptive_control_ros/config/tr_composite.yaml), payload circle (trajectory_ros/config/
tr_circle.yaml), 1 s of sim time. (a) plant_node, trajectory_node and controller_node with those
parameter files, in lockstep; a test node records /joint_states, /reference and
/effort_controller/commands. (b) ``runner.run_closed_loop`` over the core objects built from the
same files the way the nodes build them (``experiment``; test_faults.py uses it as the oracle
of a faulty run).

Measured: positions, velocities, commands and applied efforts agree to 2.3e-16 (runner) and
bit for bit (runner fed the reference at the stamps as the nodes see them). The only difference
is the time at which the reference is evaluated: the runner takes t_k = k * T, the nodes the
stamp sec + 1e-9 nanosec (``stamp_seconds``) of k * 1e6 ns; the two differ by one ulp at 287
of the 1001 stamps, which moves q_d by 4.4e-16.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from adaptive_control_ros.build import build_law, build_plant, build_reference, ros_parameters
from adaptive_control_ros.runner import LoopLog, run_closed_loop
from msgs_schema.layouts import stamp_seconds

ROOT = Path(__file__).resolve().parents[1]
PLANT_CONFIG = ROOT / "plant_sim_ros" / "config" / "tr_robot.yaml"
TRAJECTORY_CONFIG = ROOT / "trajectory_ros" / "config" / "tr_circle.yaml"
CONTROLLER_CONFIG = ROOT / "adaptive_control_ros" / "config" / "tr_composite.yaml"
DURATION = 1.0
TOLERANCE = 1e-12


def experiment():
    """(plant, law, reference) built from the three parameter files as plant_node,
    controller_node and trajectory_node build theirs (adaptive_control_ros.build)."""
    plant = build_plant(ros_parameters(PLANT_CONFIG, "plant"))
    law = build_law(ros_parameters(CONTROLLER_CONFIG, "controller"))
    reference = build_reference(ros_parameters(TRAJECTORY_CONFIG, "trajectory"))
    return plant, law, reference


def at_stamps(reference, period: float):
    """``reference`` evaluated at t_k as a node reads it from the stamp of k periods (integer
    ns, then ``stamp_seconds``) instead of the runner's k * T."""
    period_ns = int(round(period * 1e9))

    def evaluate(t: float):
        ns = int(round(t / period)) * period_ns
        return reference(stamp_seconds(Time(sec=ns // 10**9, nanosec=ns % 10**9)))

    return evaluate


def inprocess_run(duration: float = DURATION, stamped: bool = False):
    """The runner's ``LoopLog`` of ``duration`` s and the final (q, q') it leaves the plant in;
    ``stamped``: the reference at the nodes' stamps (``at_stamps``)."""
    plant, law, reference = experiment()
    if stamped:
        reference = at_stamps(reference, plant.control_period)
    log: LoopLog = run_closed_loop(plant, law, reference, duration)
    return log, plant.position.copy(), plant.velocity.copy()


def rows_by_stamp(states: list) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(stamp ns, q, q', applied effort) of each distinct stamp of recorded JointStates, in
    stamp order, joints [x, phi] (a re-announced state repeats its stamp with equal values)."""
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in states])
    unique, first = np.unique(stamps, return_index=True)
    idx = [list(states[0].name).index(j) for j in ("x", "phi")]
    rows = [states[i] for i in first]
    q, dq, effort = (np.array([np.asarray(getattr(m, f))[idx] for m in rows])
                     for f in ("position", "velocity", "effort"))
    return unique, q, dq, effort


def deviations(log: LoopLog, q_end, dq_end, q, dq, applied, commands) -> dict[str, float]:
    """Largest differences between a recorded ROS run and a runner log of the same steps."""
    steps = log.t.size
    return {
        "position": float(np.abs(q[: steps + 1] - np.vstack([log.q, q_end])).max()),
        "velocity": float(np.abs(dq[: steps + 1] - np.vstack([log.dq, dq_end])).max()),
        "command": float(np.abs(np.asarray(commands[:steps]) - log.effort).max()),
        "applied effort": float(np.abs(applied[1: steps + 1] - log.effort).max()),
    }


@pytest.mark.ros
def test_lockstep_graph_equals_inprocess_runner(tmp_path):
    from msgs_schema.testing import require_isolated_network

    require_isolated_network()
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from msgs_schema import qos, topics
    from msgs_schema.testing import NodeProcess, spin_until, wait_matched

    class Listener(Node):
        def __init__(self):
            super().__init__("equality_listener")
            self.states, self.references, self.commands = [], [], []
            self.create_subscription(JointState, topics.JOINT_STATES, self.states.append, qos.LOOP)
            self.readers = [
                self.create_subscription(Float64MultiArray, topics.REFERENCE,
                                         lambda m: self.references.append(np.array(m.data)),
                                         qos.LOOP),
                self.create_subscription(Float64MultiArray, topics.EFFORT_COMMANDS,
                                         lambda m: self.commands.append(np.array(m.data)),
                                         qos.LOOP)]

    steps = int(round(DURATION / 1e-3))
    rclpy.init()
    node = Listener()
    executor = EventsExecutor()  # keeps up with the loop: a lagging listener slows it down
    executor.add_node(node)
    logs = {name: tmp_path / f"{name}.log" for name in ("plant", "trajectory", "controller")}
    trajectory = NodeProcess("trajectory_ros", "trajectory_node",
                             ["--ros-args", "--params-file", str(TRAJECTORY_CONFIG)],
                             log=logs["trajectory"])
    controller = NodeProcess("adaptive_control_ros", "controller_node",
                             ["--ros-args", "--params-file", str(CONTROLLER_CONFIG)],
                             log=logs["controller"])
    # state 0 goes out once trajectory, controller and this listener subscribe /joint_states;
    # the plant starts once the listener's readers have matched the other publishers
    plant = NodeProcess("plant_sim_ros", "plant_node",
                        ["--ros-args", "--params-file", str(PLANT_CONFIG),
                         "-p", f"stop_after:={DURATION}", "-p", "wait_for_subscribers:=3"],
                        log=logs["plant"])
    try:
        with trajectory, controller:
            wait_matched(node, 90, subscriptions=node.readers, executor=executor)
            with plant:
                finished = spin_until(node, lambda: plant.proc.poll() is not None, 120, executor)
                answered = spin_until(node, lambda: len(node.commands) > steps, 60, executor)
            codes = (plant.proc.returncode, controller.stop(), trajectory.stop())
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    text = "\n".join(f"--- {k}\n{v.read_text()}" for k, v in logs.items())
    assert finished and answered, text
    assert codes == (0, 0, 0), text

    stamps, q, dq, applied = rows_by_stamp(node.states)
    np.testing.assert_array_equal(stamps, np.arange(steps + 1) * 1_000_000)
    assert np.all(applied[0] == 0.0)
    # exactly one command per state (1000 stepped, the answer to the final state unused)
    assert len(node.commands) == steps + 1, text
    references = np.array(node.references)
    # one per state, and (publish_ahead) the one of the stamp after the final state
    np.testing.assert_array_equal(np.rint(references[:, 0] * 1e9).astype(np.int64),
                                  np.arange(steps + 2) * 1_000_000)

    for stamped, bound in ((False, TOLERANCE), (True, 0.0)):
        log, q_end, dq_end = inprocess_run(stamped=stamped)
        np.testing.assert_array_equal(stamps[:steps], np.rint(log.t * 1e9).astype(np.int64))
        deviation = deviations(log, q_end, dq_end, q, dq, applied, node.commands)
        deviation["reference"] = float(np.abs(references[:steps, 1:3] - log.q_d).max())
        print(("reference at the stamps: " if stamped else "runner: ") + str(deviation))
        assert all(d <= bound for d in deviation.values()), (stamped, deviation)
    # a real experiment: the payload tracks the circle, the adaptation moves the estimate
    assert np.abs(log.position_error).max() < 5e-3
    assert np.abs(log.position_error[-1]).max() < 1e-4
    assert np.abs(log.parameter_estimate[-1] - log.parameter_estimate[0]).max() > 1.0
