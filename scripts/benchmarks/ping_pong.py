"""Round trip of a sensor_msgs/JointState between rclpy processes: the DDS limit of a loop.

``--processes 2`` (default) is ping-pong: this process publishes on /bench/ring_0, an echo
process republishes each message it takes on /bench/ring_1, and this process times the round
trip (wall clock from publish to the callback). ``--processes 3`` is a ring of three (the
plant -> trajectory -> controller -> plant path of a lockstep cycle is three such hops). One
message is in flight at a time, with the loop's QoS (msgs_schema.qos.LOOP), as in lockstep.
``--executor`` events (rclpy EventsExecutor, what every loop node runs) or single
(SingleThreadedExecutor, rclpy's default).

Run inside scripts/ns.sh (scripts/bench.sh does).
"""
from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time

from benchlib import emit, log, require_namespace, stats_us

TOPIC = "/bench/ring_{}"


def _executor(kind: str):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    return EventsExecutor() if kind == "events" else SingleThreadedExecutor()


def _state(joints: int):
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.name = [f"joint{i}" for i in range(joints)]
    msg.position = [0.1 * i for i in range(joints)]
    msg.velocity = [0.2 * i for i in range(joints)]
    msg.effort = [0.3 * i for i in range(joints)]
    return msg


def echo(index: int, kind: str) -> None:
    """Republish every message of ring_{index-1} on ring_{index} until SIGINT."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from sensor_msgs.msg import JointState
    from msgs_schema import qos
    rclpy.init()
    node = rclpy.create_node(f"bench_echo_{index}")
    pub = node.create_publisher(JointState, TOPIC.format(index), qos.LOOP)
    node.create_subscription(JointState, TOPIC.format(index - 1), pub.publish, qos.LOOP)
    executor = _executor(kind)
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):  # SIGINT: in the spin or in rclpy's handler
        pass
    finally:
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


def ring(processes: int, messages: int, warmup: int, kind: str, joints: int) -> dict:
    import rclpy
    from sensor_msgs.msg import JointState
    from msgs_schema import qos
    echoes = [subprocess.Popen([sys.executable, __file__, "--echo", str(i), "--executor", kind])
              for i in range(1, processes)]
    rclpy.init()
    node = rclpy.create_node("bench_ring_0")
    pub = node.create_publisher(JointState, TOPIC.format(0), qos.LOOP)
    back = []
    node.create_subscription(JointState, TOPIC.format(processes - 1),
                             lambda m: back.append(time.perf_counter()), qos.LOOP)
    executor = _executor(kind)
    executor.add_node(node)
    msg = _state(joints)
    try:
        deadline = time.monotonic() + 60.0
        while not (pub.get_subscription_count() > 0
                   and node.count_publishers(TOPIC.format(processes - 1)) > 0):
            if time.monotonic() > deadline:
                raise TimeoutError("the echo processes did not match")
            executor.spin_once(timeout_sec=0.05)
        # the ring is matched when a probe comes back
        while not back:
            pub.publish(msg)
            end = time.monotonic() + 0.5
            while not back and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
        times = []
        for k in range(warmup + messages):
            back.clear()
            t0 = time.perf_counter()
            pub.publish(msg)
            while not back:
                executor.spin_once(timeout_sec=1.0)
            times.append(back[0] - t0)
    finally:
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
        for p in echoes:
            p.send_signal(signal.SIGINT)
        for p in echoes:
            p.wait(10)
    rtt = stats_us(times[warmup:])
    return {"processes": processes, "executor": kind, "joints": joints, "round_trip": rtt,
            "per_hop_us": rtt["median_us"] / processes, "cycles_per_s": 1e6 / rtt["median_us"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--messages", type=int, default=3000)
    parser.add_argument("--warmup", type=int, default=300)
    parser.add_argument("--executor", choices=("events", "single"), default="events")
    parser.add_argument("--joints", type=int, default=2, help="JointState size (TR-robot: 2)")
    parser.add_argument("--echo", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    require_namespace()
    if args.echo is not None:
        echo(args.echo, args.executor)
        return
    log(f"ring of {args.processes} processes, {args.executor} executor, {args.messages} messages")
    result = ring(args.processes, args.messages, args.warmup, args.executor, args.joints)
    log(f"  round trip median {result['round_trip']['median_us']:.0f} us, "
        f"p99 {result['round_trip']['p99_us']:.0f} us")
    emit(result)


if __name__ == "__main__":
    main()
