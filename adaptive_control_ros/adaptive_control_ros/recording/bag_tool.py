"""bag_tool info BAG | play BAG [--rate R] [--topics T...] [--wait-for-subscribers N]: what a
bag holds, and a recorded run published again, as ``ros2 bag info`` and ``ros2 bag play`` do
(scripts/bag.sh).

``play`` publishes every message of the bag (or of ``--topics``) as it was recorded, raw CDR
with its own stamps, at the recorded receive times scaled by ``--rate`` (2: twice as fast), so
that live_view, topic.sh and the analysis tools watch a recorded run as a live one. Each topic is
published with its recorded reliability and durability and a keep-last depth of 10000, so a
reader that lags drops nothing. ``--wait-for-subscribers N`` holds the first message until
every played topic has N matched subscriptions (a reader that joins late misses the start, as
with ros2 bag play). The schedule is absolute (message i at start + t_i / rate): a late message
is sent at once and the next ones keep the recorded times. Ctrl-C ends either quietly with exit
code 0.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path
from typing import Callable, Iterable, Iterator, Optional, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from msgs_schema import qos
from msgs_schema.runtime import init_tool

from .bag_info import connections, info_text, recorded

NAME = "bag_tool"
ACK_TIMEOUT_S = 5.0
"""At the end, wall seconds at most for the readers to acknowledge the last messages."""


def _message_class(msgtype: str):
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _profile(connection) -> QoSProfile:
    profiles = getattr(connection.ext, "offered_qos_profiles", None) or []
    reliability, durability = ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE
    if profiles:
        reliability = ReliabilityPolicy(profiles[0].reliability.value)
        durability = DurabilityPolicy(profiles[0].durability.value)
    return QoSProfile(depth=qos.LOOP.depth, reliability=reliability, durability=durability)


def paced(messages: Iterable[tuple[object, float, bytes]], rate: float, start: float,
          stop: list, clock: Callable[[], float] = time.monotonic,
          sleep: Callable[[float], None] = time.sleep) -> Iterator[tuple[object, bytes]]:
    """The recorded (connection, offset, data) items, each handed out once ``clock()`` has
    reached its due time start + offset / rate (the absolute schedule: a late item goes at
    once, the next keep their times), in sleeps of at most 0.1 s so that ``stop`` (set by
    Ctrl-C) ends the wait promptly."""
    for connection, offset, data in messages:
        due = start + offset / rate
        while not stop and (left := due - clock()) > 0:
            sleep(min(left, 0.1))
        if stop:
            return
        yield connection, data


def play(args, argv: Sequence[str]) -> int:
    played = connections(args.bag, args.topics or ())  # refusals before rclpy starts
    stop = init_tool(list(argv))
    node = rclpy.create_node(NAME, start_parameter_services=False)
    publishers = {c.topic: node.create_publisher(_message_class(c.msgtype), c.topic, _profile(c))
                  for c in played}
    sent = 0
    try:
        def short_of_readers() -> bool:
            return any(p.get_subscription_count() < args.wait_for_subscribers
                       for p in publishers.values())

        while args.wait_for_subscribers and not stop and short_of_readers():
            rclpy.spin_once(node, timeout_sec=0.05)
        print(f"{NAME}: playing {args.bag} at rate {args.rate:g} ({', '.join(sorted(publishers))})",
              flush=True)
        start = time.monotonic()
        for connection, data in paced(recorded(args.bag, args.topics or ()), args.rate, start,
                                      stop):
            publishers[connection.topic].publish(data)
            sent += 1
        span = time.monotonic() - start
        if not stop:  # the last messages reach their readers before the writers go
            for publisher in publishers.values():
                publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        print(f"{NAME}: {'stopped after' if stop else 'played'} {sent} messages in {span:.3f} s",
              flush=True)
        return 0
    except KeyboardInterrupt:  # a second Ctrl-C
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=NAME, description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="what the bag holds")
    info.add_argument("bag", type=Path)
    q = sub.add_parser("play", help="publish the bag's messages at their recorded times")
    q.add_argument("bag", type=Path)
    q.add_argument("--rate", type=float, default=1.0, help="speed factor (2: twice as fast)")
    q.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    q.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                   help="hold the first message until every played topic has N subscribers")
    args = p.parse_args(list(argv))
    if getattr(args, "rate", 1.0) <= 0:
        p.error(f"--rate {args.rate}: a speed factor > 0 is needed")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(remove_ros_args(argv))
    try:
        if args.command == "info":
            print(info_text(args.bag))
            return 0
        return play(args, argv)
    except (FileNotFoundError, ValueError) as err:
        print(f"{NAME}: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
