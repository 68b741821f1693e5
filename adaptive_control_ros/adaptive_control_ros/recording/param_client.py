"""param_client get|set|list|describe|dump NODE [NAME [VALUE]]: a running node's parameters
through the standard rcl_interfaces services (/NODE/get_parameters, set_parameters,
list_parameters, describe_parameters), for machines without the ``ros2 param`` CLI.

``dump NODE`` prints every parameter of the node as a params file (``ros2 param dump``'s
format: the node's own section, ``/NODE: ros__parameters:``), so ``dump NODE > FILE.yaml`` and
``--ros-args --params-file FILE.yaml`` start the node again with the same values. A refused
set prints the node's reason and, where the value had the wrong type, what the parameter takes
(its description and type); for a read-only one, that it is given at start-up.

VALUE is YAML, typed as ``ros2 param set`` types it (rclpy.parameter.get_parameter_value): ``50``
is an integer, ``50.0`` a double, ``[1, 2]`` an integer array, ``true`` a bool, ``name`` a string.
Exit code: 0 done, 1 refused by the node (its reason printed) or no such parameter, 2 the node's
parameter services did not answer within ``--timeout`` seconds, 130 on Ctrl-C (a set may or may
not have been taken: ``get`` says).

``set --at T NODE NAME VALUE`` sets the value at sim time T of a lockstep run, on any machine
alike: it asks the plant (``--plant``, default /plant) to pause at T (its ``pause_at``
parameter, unless already set to T), waits until the plant reports on /plant/status that it
holds the state of stamp T unpublished, sets the value, and resumes the plant (``~/resume``),
so every step from T on uses the new value and every step before it the old one.
"""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

import rclpy
import yaml
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import get_parameter_value, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.utilities import remove_ros_args

from msgs_schema.parameter_calls import NoAnswer, call_again, call_until_taken, set_parameter

TYPE_NAMES = {
    getattr(ParameterType, name): name[len("PARAMETER_"):].lower()
    for name in dir(ParameterType) if name.startswith("PARAMETER_")
}
"""ParameterType value -> ``double``, ``integer_array``, ... (``not_set`` for 0)."""


def _resume(node, resume, status: dict, timeout: float) -> str:
    """Trigger the plant's ``~/resume`` until it answers or its status shows it running again
    (``parameter_calls.call_until_taken``: sent again after a dropped answer, it would get "not
    paused")."""
    answer = call_until_taken(node, lambda: resume.call_async(Trigger.Request()),
                              lambda: status.get("paused", [1.0])[0] == 0.0, timeout, "resume")
    return answer.message if answer is not None else \
        f"resumed (status at sim time {status['stamp'][0]:.6f} s)"


def set_at_sim_time(node, args: argparse.Namespace) -> int:
    """``set --at T``: pause the lockstep plant at T, set, resume (see the module docstring)."""
    from msgs_schema import qos, topics
    from msgs_schema.layouts import PLANT_STATUS_LAYOUT

    status = {}
    node.create_subscription(Float64MultiArray, topics.PLANT_STATUS,
                             lambda m: status.update(PLANT_STATUS_LAYOUT.decode(m)), qos.LOOP)
    plant = AsyncParameterClient(node, args.plant)
    if not plant.wait_for_services(timeout_sec=args.timeout):
        raise NoAnswer(f"plant {args.plant} not found within {args.timeout} s")
    current = call_again(node, lambda: plant.get_parameters(["pause_at"]), args.timeout,
                         "get_parameters")
    if parameter_value_to_python(current.values[0]) != args.at:
        ok, reason = set_parameter(node, plant, "pause_at", get_parameter_value(str(float(args.at))),
                                   args.timeout)
        if not ok:
            print(f"Setting parameter failed: {args.plant} cannot pause at {args.at} s: {reason}")
            return 1
    resume = node.create_client(Trigger, f"{args.plant.rstrip('/')}/resume")
    # as long as the run takes to reach T; only a plant that is gone ends the wait
    while not (status.get("paused", [0.0])[0] == 1.0 and status["stamp"][0] >= args.at - 1e-9):
        rclpy.spin_once(node, timeout_sec=0.1)
        if not plant.services_are_ready():
            raise NoAnswer(f"plant {args.plant} went away before sim time {args.at} s")
        if status and status["paused"][0] == 0.0 and status["stamp"][0] > args.at + 1e-9:
            print(f"Setting parameter failed: {args.plant} went past {args.at} s unpaused "
                  f"(resumed by another client?), now at {status['stamp'][0]:.6f} s")
            return 1
    print(f"{args.plant} paused at sim time {status['stamp'][0]:.6f} s")
    code = run(node, args)
    if not resume.wait_for_service(timeout_sec=args.timeout):
        raise NoAnswer(f"no {args.plant}/resume service within {args.timeout} s")
    print(f"{args.plant}: {_resume(node, resume, status, args.timeout)}")
    return code


def run(node, args: argparse.Namespace) -> int:
    """One command against ``args.node``; prints its outcome, returns the exit code."""
    client = AsyncParameterClient(node, args.node)
    if not client.wait_for_services(timeout_sec=args.timeout):
        raise NoAnswer(
            f"node {args.node} not found: its parameter services did not appear within "
            f"{args.timeout} s"
        )
    if args.command == "list":
        result = call_again(node, client.list_parameters, args.timeout, "list_parameters")
        for name in sorted(result.result.names):
            print(f"  {name}")
        return 0
    if args.command == "get":
        values = call_again(node, lambda: client.get_parameters([args.name]), args.timeout,
                            "get_parameters").values
        if not values or values[0].type == ParameterType.PARAMETER_NOT_SET:
            print(f"Parameter not set: {args.node} has no parameter {args.name}")
            return 1
        print(f"{TYPE_NAMES[values[0].type]} {args.name} = {parameter_value_to_python(values[0])}")
        return 0
    if args.command == "describe":
        descriptors = call_again(node, lambda: client.describe_parameters([args.name]),
                                 args.timeout, "describe_parameters").descriptors
        if not descriptors or descriptors[0].type == ParameterType.PARAMETER_NOT_SET:
            print(f"Parameter not set: {args.node} has no parameter {args.name}")
            return 1
        d = descriptors[0]
        print(f"Parameter name: {d.name}\n  Type: {TYPE_NAMES[d.type]}\n"
              f"  Description: {d.description}\n  Read only: {d.read_only}")
        for r in list(d.floating_point_range) + list(d.integer_range):
            print(f"  Range: from {r.from_value} to {r.to_value}, step {r.step}")
        return 0
    if args.command == "dump":
        print(dump(node, client, args), end="")
        return 0
    value = get_parameter_value(args.value)
    successful, reason = set_parameter(node, client, args.name, value, args.timeout)
    if successful:
        print(f"Set parameter successful: {args.name} = {parameter_value_to_python(value)}")
        return 0
    print(f"Setting parameter failed: {reason}")
    if reason.startswith("Wrong parameter type"):
        print(f"  {_accepted(node, client, args)}")
    elif reason.startswith("Trying to set a read-only parameter"):
        print(f"  {args.name} is fixed for the node's life: give it at start-up "
              f"(--ros-args -p {args.name}:=VALUE)")
    return 1


def _accepted(node, client, args) -> str:
    """What the parameter takes, from its descriptor: type and description."""
    (d,) = call_again(node, lambda: client.describe_parameters([args.name]), args.timeout,
                      "describe_parameters").descriptors
    return f"{args.name} takes a {TYPE_NAMES[d.type].replace('_', ' ')}: {d.description}"


def dump(node, client, args) -> str:
    """Every parameter of ``args.node`` as a params file of its own section."""
    names = sorted(call_again(node, client.list_parameters, args.timeout,
                              "list_parameters").result.names)
    values = call_again(node, lambda: client.get_parameters(names), args.timeout,
                        "get_parameters").values
    fqn = "/" + args.node.lstrip("/")
    content = {fqn: {"ros__parameters": {
        name: parameter_value_to_python(value) for name, value in zip(names, values)}}}
    return yaml.safe_dump(content, default_flow_style=None, sort_keys=False, width=100)


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="param_client", description=__doc__.splitlines()[0])
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the node")
    # --timeout after the command too (``set --timeout 60 --at 3 ...``)
    timeout = argparse.ArgumentParser(add_help=False)
    timeout.add_argument("--timeout", type=float, default=argparse.SUPPRESS,
                         help="seconds to wait for the node")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="names of the node's parameters",
                   parents=[timeout]).add_argument("node")
    for name in ("get", "describe"):
        q = sub.add_parser(name, help=f"{name} one parameter", parents=[timeout])
        q.add_argument("node")
        q.add_argument("name")
    sub.add_parser("dump", help="every parameter as a params file (the node's own section)",
                   parents=[timeout]).add_argument("node")
    q = sub.add_parser("set", help="set one parameter; prints the node's acceptance or reason",
                       parents=[timeout])
    q.add_argument("--at", type=float, metavar="T", help="at sim time T > 0 of a lockstep run: "
                   "the plant pauses at T until the value is set")
    q.add_argument("--plant", default="/plant", help="the plant node, for --at")
    q.add_argument("node")
    q.add_argument("name")
    q.add_argument("value", help="YAML value")
    args = p.parse_args(argv)
    if getattr(args, "at", None) is not None and not args.at > 0:
        p.error(f"--at {args.at}: a sim time > 0 is needed")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(remove_ros_args(argv))
    rclpy.init(args=argv)
    node = rclpy.create_node("param_client", start_parameter_services=False)
    try:
        if getattr(args, "at", None) is not None:
            return set_at_sim_time(node, args)
        return run(node, args)
    except NoAnswer as exc:
        print(f"param_client: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: whether a set was taken is unknown (param.sh get says)
        print("param_client: interrupted", file=sys.stderr)
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
