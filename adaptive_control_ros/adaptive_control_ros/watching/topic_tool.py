"""topic_tool list | info TOPIC | echo TOPIC [--field NAME] [--once] | hz TOPIC: the subset of
``ros2 topic`` that users reach for, with the project's labelled Float64MultiArray fields printed
by name (``topic_format``; scripts/topic.sh runs ``ros2 topic`` where it exists for anything
else).

- ``list``: the graph's topics with their types (after ``--wait`` s of discovery).
- ``info``: a topic's type, its publishers and subscribers by node with their QoS.
- ``echo``: each message as ``field: value`` lines, separated by ``---``; ``--once`` exits after
  the first. A labelled message that does not match its own layout is printed as raw data with
  the reason.
- ``hz``: the rate from the middleware's receive times of the last ``--window`` messages,
  printed every wall second; ``--count N`` exits after N messages with the final statistics.

A topic nobody publishes is said on stderr after ``SAY_MISSING_S`` (the wait goes on until
``--wait``). Ctrl-C (SIGINT, SIGTERM) ends every verb quietly with exit code 0 (hz prints its
statistics so far): nothing is lost. Subscriptions are reliable where every publisher of the
topic is (else best effort), volatile, keep-last 10000, so that a lockstep loop's messages are
all seen.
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
from msgs_schema.runtime import init_tool
from msgs_schema.layouts import SchemaError

from .topic_format import RateMeter, format_message


def _message_class(msgtype: str):
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


SAY_MISSING_S = 1.0
"""Wall seconds of discovery before a topic without a publisher is said (Fast DDS's profile
announces every 0.5 s: a running publisher is seen well before)."""


def _wait_for_topic(node, args) -> Optional[str]:
    """The type of ``args.topic`` once a publisher is seen, None after ``args.wait`` s or on
    Ctrl-C."""
    start = time.monotonic()
    said = False
    while time.monotonic() - start < args.wait and not args.stop:
        types = dict(node.get_topic_names_and_types()).get(args.topic)
        if types and node.get_publishers_info_by_topic(args.topic):
            return types[0]
        if not said and time.monotonic() - start >= SAY_MISSING_S:
            said = True
            print(f"topic_tool: nobody publishes {args.topic} "
                  f"({'known, with no publisher' if types else 'not in the graph'}); waiting up "
                  f"to {args.wait:g} s (topic.sh list: the topics there are)", file=sys.stderr,
                  flush=True)
        rclpy.spin_once(node, timeout_sec=0.1)
    if not args.stop:
        print(f"topic_tool: no publisher of {args.topic} within {args.wait:g} s", file=sys.stderr)
    return None


def _profile(node, topic: str) -> QoSProfile:
    publishers = node.get_publishers_info_by_topic(topic)
    reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    return QoSProfile(depth=qos.LOOP.depth, reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT, durability=qos.LOOP.durability)


def _spin_for(node, args, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not args.stop:
        rclpy.spin_once(node, timeout_sec=0.1)


def cmd_list(node, args) -> int:
    _spin_for(node, args, args.wait)
    if not args.stop:
        for name, types in sorted(node.get_topic_names_and_types()):
            print(f"{name} [{', '.join(types)}]")
    return 0


UNKNOWN = "_NODE_NAME_UNKNOWN_"


def _node_of(info) -> str:
    return f"{info.node_namespace.rstrip('/')}/{info.node_name}"


def _endpoint_text(info) -> str:
    q = info.qos_profile
    return f"  {_node_of(info)} ({q.reliability.name.lower()}, {q.durability.name.lower()})"


def cmd_info(node, args) -> int:
    """Type, publishers and subscribers of ``args.topic`` (``ros2 topic info -v``, shorter),
    after ``--wait`` s of discovery or as soon as it has a publisher."""
    own = node.get_fully_qualified_name()

    def seen() -> bool:
        """A publisher besides this tool, every endpoint's node known (an endpoint is
        discovered before its participant's node names: ``_NODE_NAME_UNKNOWN_`` meanwhile)."""
        ends = (node.get_publishers_info_by_topic(args.topic)
                + node.get_subscriptions_info_by_topic(args.topic))
        return (any(_node_of(p) != own for p in node.get_publishers_info_by_topic(args.topic))
                and not any(UNKNOWN in _node_of(e) for e in ends))

    deadline = time.monotonic() + args.wait
    while time.monotonic() < deadline and not args.stop:
        if seen():
            break
        rclpy.spin_once(node, timeout_sec=0.1)
    if args.stop:
        return 0
    types = dict(node.get_topic_names_and_types()).get(args.topic)
    if not types:
        print(f"topic_tool: unknown topic {args.topic} (topic.sh list: the topics there are)",
              file=sys.stderr)
        return 1
    # this tool's /rosout publisher is not the graph's
    publishers = [p for p in node.get_publishers_info_by_topic(args.topic) if _node_of(p) != own]
    subscribers = [s for s in node.get_subscriptions_info_by_topic(args.topic)
                   if _node_of(s) != own]
    lines = [f"Type: {', '.join(types)}", f"Publisher count: {len(publishers)}"]
    lines += [_endpoint_text(p) for p in publishers]
    lines += [f"Subscription count: {len(subscribers)}"] + [_endpoint_text(s) for s in subscribers]
    print("\n".join(lines))
    return 0


def cmd_echo(node, args) -> int:
    msgtype = _wait_for_topic(node, args)
    if msgtype is None:
        return 0 if args.stop else 2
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
    while not args.stop and printed[0] >= 0 and not (args.once and printed[0]):
        rclpy.spin_once(node, timeout_sec=0.1)
    return 1 if printed[0] < 0 else 0


def cmd_hz(node, args) -> int:
    msgtype = _wait_for_topic(node, args)
    if msgtype is None:
        return 0 if args.stop else 2
    meter = RateMeter(args.window)

    def on_message(_data, info=None) -> None:
        meter.add(info.get("received_timestamp") or time.time_ns())

    sub = node.create_subscription(_message_class(msgtype), args.topic, on_message,
                                   _profile(node, args.topic), raw=True)
    rclpy_compat.with_message_info(sub)  # receive times
    next_report = time.monotonic() + 1.0
    while not args.stop and not (args.count and meter.total >= args.count):
        rclpy.spin_once(node, timeout_sec=0.1)
        if time.monotonic() >= next_report:
            next_report += 1.0
            rate = meter.rate()
            print(rate.text() if rate else "no new messages", flush=True)
    rate = meter.rate()
    if rate is not None and (args.count or args.stop):
        print(rate.text(), flush=True)
    return 0


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="topic_tool", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    ls = sub.add_parser("list", help="topics and their types")
    ls.add_argument("--wait", type=float, default=1.0, help="seconds of discovery first")
    info = sub.add_parser("info", help="a topic's type, publishers and subscribers")
    info.add_argument("topic")
    info.add_argument("--wait", type=float, default=1.0,
                      help="seconds of discovery at most (less once a publisher is seen)")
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
    args.stop = init_tool(argv)
    node = rclpy.create_node("topic_tool", start_parameter_services=False)
    verbs = {"list": cmd_list, "info": cmd_info, "echo": cmd_echo, "hz": cmd_hz}
    try:
        return verbs[args.command](node, args)
    except KeyboardInterrupt:  # a second Ctrl-C
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
