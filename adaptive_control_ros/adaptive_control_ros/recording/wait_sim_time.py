"""wait_sim_time T [--timeout S]: exit 0 once /clock has reached T seconds of sim time (exit 2
if it has not within S wall seconds), so that a script can act at a sim time, e.g. retune a
gain at t = 1 s of a lockstep run whatever the machine's speed:

    scripts/ros2run.sh adaptive_control_ros wait_sim_time 1.0 && scripts/param.sh set ...
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Optional, Sequence

import rclpy
from rosgraph_msgs.msg import Clock
from rclpy.utilities import remove_ros_args

from msgs_schema import qos, topics
from msgs_schema.layouts import stamp_seconds


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p = argparse.ArgumentParser(prog="wait_sim_time", description=__doc__.splitlines()[0])
    p.add_argument("time", type=float, help="sim time to wait for (s)")
    p.add_argument("--timeout", type=float, default=600.0, help="wall seconds to wait at most")
    args = p.parse_args(remove_ros_args(argv))
    rclpy.init(args=argv)
    node = rclpy.create_node("wait_sim_time", start_parameter_services=False)
    now = [-float("inf")]
    node.create_subscription(Clock, topics.CLOCK, lambda m: now.__setitem__(0, stamp_seconds(m.clock)),
                             qos.CLOCK)
    deadline = time.monotonic() + args.timeout
    try:
        while now[0] < args.time and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if now[0] < args.time:
        print(f"wait_sim_time: /clock at {now[0]} s, not {args.time} s, after {args.timeout} s",
              file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
