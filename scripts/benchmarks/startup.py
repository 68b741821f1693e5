"""Start-up of controller_node in the lockstep loop: the wall time from the controller's process
start to the first answered state (the plant's first /joint_states of a stamp after 0, which it
publishes once the controller's command for stamp 0 arrived).

trajectory_node and plant_node (TR-robot, tr_circle, the ``--law``'s package config) are started
first and left waiting: the plant publishes its first state only once /joint_states has three
subscriptions (trajectory, controller, this probe) and the command topic a publisher. Then
controller_node is started; a probe in this process takes the arrival time of each state.
``--runs`` start-ups one after the other (the first of a fresh source tree may compile the
law's kernels into numba's on-disk cache; the later ones load them). Run inside scripts/ns.sh.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from benchlib import Graph, config, emit, log, require_namespace


def start_up(law: str, workdir: Path, timeout: float = 120.0) -> float:
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from msgs_schema import qos, topics
    from msgs_schema.layouts import stamp_seconds
    answered: list[float] = []
    rclpy.init()
    node = rclpy.create_node("bench_startup_probe")

    def on_state(msg) -> None:
        if not answered and stamp_seconds(msg.header.stamp) > 0:
            answered.append(time.monotonic())

    node.create_subscription(JointState, topics.JOINT_STATES, on_state, qos.LOOP)
    executor = EventsExecutor()
    executor.add_node(node)
    graph = Graph(workdir / "logs")
    try:
        with graph:
            graph.start("trajectory", "trajectory_ros", "trajectory_node",
                        ["--params-file", str(config("trajectory", "tr_circle"))])
            graph.start("plant", "plant_sim_ros", "plant_node",
                        ["--params-file", str(config("plant", "tr_robot")),
                         "-p", "stop_after:=0.2", "-p", "wait_for_subscribers:=3"])
            deadline = time.monotonic() + timeout
            while node.count_publishers(topics.JOINT_STATES) < 1 or \
                    node.count_subscribers(topics.JOINT_STATES) < 2:  # plant, trajectory ready
                if time.monotonic() > deadline:
                    raise TimeoutError(f"plant and trajectory not up within {timeout} s")
                executor.spin_once(timeout_sec=0.05)
            started = time.monotonic()
            graph.start("controller", "adaptive_control_ros", "controller_node",
                        ["--params-file", str(config("controller", f"tr_{law}"))])
            while not answered:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no answered state within {timeout} s; logs in {graph.logdir}")
                executor.spin_once(timeout_sec=0.01)
            graph.stop()
    finally:
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    return answered[0] - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--law", default="composite")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    require_namespace()
    with tempfile.TemporaryDirectory() as tmp:
        seconds = [start_up(args.law, Path(tmp) / str(k)) for k in range(args.runs)]
        for k, s in enumerate(seconds):
            log(f"  controller start-up {k}: {s:.2f} s")
    emit({"law": args.law, "runs_s": seconds, "first_s": seconds[0],
          "later_median_s": float(np.median(seconds[1:] if len(seconds) > 1 else seconds))})


if __name__ == "__main__":
    main()
