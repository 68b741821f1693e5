"""node_tool list | info NODE: the graph's nodes, and one node's topics and services, as
``ros2 node list`` and ``ros2 node info`` print them (scripts/node.sh; the ros2 CLI where one
exists).

- ``list``: every node's fully qualified name, after ``--wait`` s of discovery (this tool's own
  node left out).
- ``info NODE``: its subscribers, publishers, service servers and clients with their types, as
  soon as the node is seen (at most ``--wait`` s); exit code 1 naming the nodes there are when it
  is not.

Ctrl-C ends either quietly with exit code 0.
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Optional, Sequence

import rclpy
from rclpy.utilities import remove_ros_args

from msgs_schema.runtime import init_tool

NAME = "node_tool"
SETTLE_S = 0.6
"""Wall seconds without a newly discovered endpoint before ``info`` prints the node's."""


def _nodes(node) -> list[str]:
    own = node.get_fully_qualified_name()
    return sorted(n for n in node.get_fully_qualified_node_names() if n != own)


def _spin_until(node, args, condition) -> bool:
    deadline = time.monotonic() + args.wait
    while time.monotonic() < deadline and not args.stop:
        if condition():
            return True
        rclpy.spin_once(node, timeout_sec=0.1)
    return condition()


def cmd_list(node, args) -> int:
    _spin_until(node, args, lambda: False)
    if not args.stop:
        print("\n".join(_nodes(node)))
    return 0


def _section(title: str, entries) -> list[str]:
    return [f"  {title}:"] + [f"    {name}: {', '.join(types)}" for name, types in sorted(entries)]


def cmd_info(node, args) -> int:
    fqn = "/" + args.node.lstrip("/")
    if not _spin_until(node, args, lambda: fqn in _nodes(node)):
        if args.stop:
            return 0
        print(f"{NAME}: no node {fqn} within {args.wait:g} s (nodes: "
              f"{', '.join(_nodes(node)) or 'none'})", file=sys.stderr)
        return 1
    namespace, _, name = fqn.rpartition("/")
    namespace = namespace or "/"

    def lines() -> list[str]:
        sections = (("Subscribers", node.get_subscriber_names_and_types_by_node),
                    ("Publishers", node.get_publisher_names_and_types_by_node),
                    ("Service Servers", node.get_service_names_and_types_by_node),
                    ("Service Clients", node.get_client_names_and_types_by_node))
        return [fqn, *(line for title, look_up in sections
                       for line in _section(title, look_up(name, namespace)))]

    # a node is seen before all its endpoints are: wait until one announcement period passes
    # without a new one (the project's Fast DDS profile announces every 0.5 s)
    previous, settle = lines(), time.monotonic() + SETTLE_S
    while time.monotonic() < settle and not args.stop:
        rclpy.spin_once(node, timeout_sec=0.05)
        if lines() != previous:
            previous, settle = lines(), time.monotonic() + SETTLE_S
    print("\n".join(previous))
    return 0


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=NAME, description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    ls = sub.add_parser("list", help="the graph's nodes")
    ls.add_argument("--wait", type=float, default=1.0, help="seconds of discovery first")
    info = sub.add_parser("info", help="a node's topics and services")
    info.add_argument("node")
    info.add_argument("--wait", type=float, default=2.0, help="seconds to wait for the node")
    return p.parse_args(list(argv))


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(remove_ros_args(argv))
    args.stop = init_tool(argv)
    node = rclpy.create_node(NAME, start_parameter_services=False)
    try:
        return {"list": cmd_list, "info": cmd_info}[args.command](node, args)
    except KeyboardInterrupt:  # a second Ctrl-C
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
