"""topic_tool list | echo TOPIC [--field NAME] [--once] | hz TOPIC: the subset of ``ros2 topic``
that users reach for, with the project's labelled Float64MultiArray fields printed by name
(``topic_format``; scripts/topic.sh runs ``ros2 topic`` where it exists for anything else).

- ``list``: the graph's topics with their types (after ``--wait`` s of discovery).
- ``echo``: each message as ``field: value`` lines, separated by ``---``; ``--once`` exits after
  the first. A labelled message that does not match its own layout is printed as raw data with
  the reason.
- ``hz``: the rate from the middleware's receive times of the last ``--window`` messages,
  printed every wall second; ``--count N`` exits after N messages with the final statistics.

Subscriptions are reliable where every publisher of the topic is (else best effort), volatile,
keep-last 10000, so that a lockstep loop's messages are all seen.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from typing import Optional, Sequence

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from msgs_schema import qos, rclpy_compat
from msgs_schema.layouts import SchemaError

from .topic_format import RateMeter, format_message


def _message_class(msgtype: str):
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _wait_for_topic(node, topic: str, timeout: float) -> Optional[str]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        types = dict(node.get_topic_names_and_types()).get(topic)
        if types and node.get_publishers_info_by_topic(topic):
            return types[0]
        rclpy.spin_once(node, timeout_sec=0.1)
    return None


def _profile(node, topic: str) -> QoSProfile:
    publishers = node.get_publishers_info_by_topic(topic)
    reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    return QoSProfile(depth=qos.LOOP.depth, reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT, durability=qos.LOOP.durability)


def cmd_list(node, args) -> int:
    deadline = time.monotonic() + args.wait
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    for name, types in sorted(node.get_topic_names_and_types()):
        print(f"{name} [{', '.join(types)}]")
    return 0


def cmd_echo(node, args) -> int:
    msgtype = _wait_for_topic(node, args.topic, args.wait)
    if msgtype is None:
        print(f"topic_tool: no publisher of {args.topic} within {args.wait} s", file=sys.stderr)
        return 2
    printed = [0]

    def on_message(msg) -> None:
        if args.once and printed[0]:
            return
        try:
            text = format_message(msg, args.field)
        except SchemaError as err:
            text = f"# {err}\n" + format_message(type(msg)(data=msg.data))
        except KeyError as err:
            print(f"topic_tool: {args.topic}: {err.args[0]}", file=sys.stderr)
            printed[0] = -1
            return
        print(text + "\n---", flush=True)
        printed[0] += 1

    node.create_subscription(_message_class(msgtype), args.topic, on_message,
                             _profile(node, args.topic))
    while rclpy.ok() and printed[0] >= 0 and not (args.once and printed[0]):
        rclpy.spin_once(node, timeout_sec=0.1)
    return 1 if printed[0] < 0 else 0


def cmd_hz(node, args) -> int:
    msgtype = _wait_for_topic(node, args.topic, args.wait)
    if msgtype is None:
        print(f"topic_tool: no publisher of {args.topic} within {args.wait} s", file=sys.stderr)
        return 2
    meter = RateMeter(args.window)

    def on_message(_data, info=None) -> None:
        meter.add(info.get("received_timestamp") or time.time_ns())

    sub = node.create_subscription(_message_class(msgtype), args.topic, on_message,
                                   _profile(node, args.topic), raw=True)
    rclpy_compat.with_message_info(sub)  # receive times
    next_report = time.monotonic() + 1.0
    while rclpy.ok() and not (args.count and meter.total >= args.count):
        rclpy.spin_once(node, timeout_sec=0.1)
        if time.monotonic() >= next_report:
            next_report += 1.0
            rate = meter.rate()
            print(rate.text() if rate else "no new messages", flush=True)
    if args.count:
        print(meter.rate().text(), flush=True)
    return 0


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="topic_tool", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    ls = sub.add_parser("list", help="topics and their types")
    ls.add_argument("--wait", type=float, default=1.0, help="seconds of discovery first")
    echo = sub.add_parser("echo", help="print a topic's messages by field")
    echo.add_argument("topic")
    echo.add_argument("--field", help="print only this field (a layout label, or dotted)")
    echo.add_argument("--once", action="store_true", help="exit after the first message")
    echo.add_argument("--wait", type=float, default=30.0, help="seconds to wait for a publisher")
    hz = sub.add_parser("hz", help="a topic's rate")
    hz.add_argument("topic")
    hz.add_argument("--window", type=int, default=10000, help="messages the rate is taken over")
    hz.add_argument("--count", type=int, default=0, help="exit after this many messages (0: never)")
    hz.add_argument("--wait", type=float, default=30.0, help="seconds to wait for a publisher")
    args = p.parse_args(list(argv))
    if getattr(args, "window", 2) < 2:
        p.error(f"--window {args.window}: at least 2 messages")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(remove_ros_args(argv))
    rclpy.init(args=argv)
    node = rclpy.create_node("topic_tool", start_parameter_services=False)
    try:
        return {"list": cmd_list, "echo": cmd_echo, "hz": cmd_hz}[args.command](node, args)
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
