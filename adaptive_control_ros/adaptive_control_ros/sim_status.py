"""sim_status --duration D [--label NAME] [--interval S]: a status line while a run goes: its sim
time from /clock, the real-time factor and the ETA (``progress.Progress``). On a terminal
(stderr a TTY) one progress bar redrawn in place; otherwise a plain line every ``--interval``
wall seconds (default 1 s on a terminal, 5 s otherwise). Exits once /clock reaches D, on
SIGINT or SIGTERM.

/clock is taken best effort, keep-last 1, between sleeps: the status costs the loop nothing but
the middleware's delivery of each tick.
"""
from __future__ import annotations

import argparse
import signal
import sys
import time
from typing import Optional, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from msgs_schema import topics
from msgs_schema.layouts import stamp_seconds

from .progress import Progress


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p = argparse.ArgumentParser(prog="sim_status", description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, required=True, help="sim seconds of the run")
    p.add_argument("--label", default="", help="name shown first (the case)")
    p.add_argument("--interval", type=float, help="wall seconds between lines")
    args = p.parse_args(remove_ros_args(argv))
    if args.duration <= 0:
        p.error(f"--duration {args.duration}: must be > 0")
    out = sys.stderr
    bar = out.isatty()
    interval = args.interval or (1.0 if bar else 5.0)
    stop = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.append(True))
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("sim_status", start_parameter_services=False)
    progress = Progress(args.duration)
    latest = []
    node.create_subscription(Clock, topics.CLOCK, lambda m: latest.append(stamp_seconds(m.clock)),
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def report() -> None:
        # the executor first hands out its own wake-ups: spin until the tick or 0.2 s
        deadline = time.monotonic() + 0.2
        while not latest and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        if latest:
            progress.add(time.monotonic(), latest[-1])
            latest.clear()
        text = progress.line(args.label, bar)
        out.write(f"\r{text}\033[K" if bar else text + "\n")
        out.flush()

    try:
        while not stop and progress.sim < args.duration - 1e-9:
            time.sleep(interval)
            report()
        if stop:  # stopped before the end: where the run got to
            report()
    finally:
        if bar:
            out.write("\n")
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
