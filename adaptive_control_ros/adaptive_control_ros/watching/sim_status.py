"""sim_status --duration D [--label NAME] [--interval S]: a status line while a run goes: its sim
time from /plant/status, the real-time factor and the ETA (``progress.Progress``). On a terminal
(stderr a TTY) one progress bar redrawn in place; otherwise a plain line every ``--interval``
wall seconds (default 1 s on a terminal, 5 s otherwise). Exits once the plant's sim time
reaches D, on SIGINT or SIGTERM.

The plant publishes /plant/status (its ``stamp`` is the sim time) once per wall second and at
its end, so the status line costs the loop nothing; a /clock reader would take every tick (an
extra reader of 1000 messages a sim second on a loaded 2-core machine).
"""
from __future__ import annotations

import argparse
import signal
import sys
import time
from typing import Optional, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, rclpy_compat, topics
from msgs_schema.layouts import PLANT_STATUS_LAYOUT, SchemaError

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

    def on_status(msg: Float64MultiArray, info: dict) -> None:
        try:
            sim = float(PLANT_STATUS_LAYOUT.decode(msg)["stamp"][0])
        except SchemaError:
            return  # not the plant's layout: no sim time in it
        latest.append((info.get("received_timestamp") or time.time_ns(), sim))

    sub = node.create_subscription(Float64MultiArray, topics.PLANT_STATUS, on_status, qos.LOOP)
    # with the receive time: the RTF is taken between the statuses' arrivals, not the reports
    rclpy_compat.with_message_info(sub)
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def report() -> None:
        # take what has come (the executor first hands out its own wake-ups)
        deadline = time.monotonic() + 0.1
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        for received_ns, sim in latest:
            progress.add(received_ns * 1e-9, sim)
        latest.clear()
        text = progress.line(args.label, bar)
        out.write(f"\r{text}\033[K" if bar else text + "\n")
        out.flush()

    try:
        while not stop and progress.sim < args.duration - 1e-9:
            wake = time.monotonic() + interval
            while not stop and time.monotonic() < wake:  # short naps: SIGINT ends it at once
                time.sleep(0.05)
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
