"""Calls to a node's parameter services that survive a lost answer: for ``param_client`` and for
every test that sets a running node's parameters.

A service whose response writer has not yet matched the client's reader drops its answer
("failed to send response (timeout)" in the node's log; seen with the plant's get_parameters
and the observer's first set_parameters of a fresh-clone suite run). ``wait_for_services``
does not cover that half of the match. So:

- ``call_again``: a request that changes nothing (get, list, describe) is sent again until
  one is answered;
- ``call_until_taken``: a request that changes the node (the plant's resume, attach_payload)
  is sent again only while the caller's ``taken()`` (the node's status, a parameter it sets)
  shows the change has not happened;
- ``set_parameter``: a set is not sent again blindly (a node announces every set it takes on
  /parameter_events, so a second set of the same value would show as a second change in a bag
  and the live view). After each attempt without an answer, get_parameters tells whether the
  node already holds the value; only if it does not is the set sent again, and a late answer
  to an earlier attempt is taken as well. A refused value is not held, so its reason comes
  back from the next attempt.

``spinner`` is the rclpy node (spun with ``rclpy.spin_once``) or the executor (its
``spin_once``) that serves the client's futures.
"""
from __future__ import annotations

import time

import rclpy
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import parameter_value_to_python

SPIN_S = 0.05


class NoAnswer(RuntimeError):
    """The node's parameter services are absent or did not reply in time."""


def spin_once(spinner, timeout: float = SPIN_S) -> None:
    """One spin of ``spinner`` (a node, by rclpy's global executor, or an executor)."""
    if hasattr(spinner, "spin_once"):
        spinner.spin_once(timeout_sec=timeout)
    else:
        rclpy.spin_once(spinner, timeout_sec=timeout)


def call(spinner, future, timeout: float, what: str):
    """The result of ``future``, spun for at most ``timeout`` s; NoAnswer naming ``what``."""
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        spin_once(spinner, min(SPIN_S, max(0.0, deadline - time.monotonic())))
    if not future.done():
        raise NoAnswer(f"no reply to {what} within {timeout} s")
    return future.result()


def call_again(spinner, request, timeout: float, what: str, attempt_s: float = 2.0):
    """``request()`` (a call that changes nothing) sent again every ``attempt_s`` until
    answered, for at most ``timeout`` s."""
    return call_until_taken(spinner, request, lambda: False, timeout, what, attempt_s)


def call_until_taken(spinner, request, taken, timeout: float, what: str,
                     attempt_s: float = 2.0):
    """The answer to ``request()`` (a call that changes the node), or None where an attempt
    went unanswered and ``taken()`` then shows its change; sent again every ``attempt_s`` while
    neither, for at most ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        left = deadline - time.monotonic()
        try:
            return call(spinner, request(), max(0.1, min(attempt_s, left)), what)
        except NoAnswer:
            spin_once(spinner)  # the change's evidence, sent with the lost answer
            if taken():
                return None
            if time.monotonic() >= deadline:
                raise NoAnswer(f"no reply to {what} within {timeout} s") from None


def set_parameter(spinner, client, name: str, value, timeout: float, attempt_s: float = 2.0):
    """SetParameters of one value (an rcl_interfaces ParameterValue) through ``client`` (an
    AsyncParameterClient): (successful, reason), sent again only while the node does not hold
    the value (module docstring)."""
    deadline = time.monotonic() + timeout
    attempts = []
    while True:
        attempts.append(client.set_parameters([ParameterMsg(name=name, value=value)]))
        end = min(deadline, time.monotonic() + attempt_s)
        while not any(f.done() for f in attempts) and time.monotonic() < end:
            spin_once(spinner)
        answered = next((f for f in attempts if f.done()), None)
        if answered is not None:
            result = answered.result().results[0]
            return result.successful, result.reason
        if time.monotonic() >= deadline:
            raise NoAnswer(f"no reply to set_parameters within {timeout} s")
        held = call_again(spinner, lambda: client.get_parameters([name]),
                          max(0.1, deadline - time.monotonic()), "get_parameters").values[0]
        if same_value(held, value):
            return True, ""  # taken; its answer was lost


TAKEN_AS = {(ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER),
            (ParameterType.PARAMETER_DOUBLE_ARRAY, ParameterType.PARAMETER_INTEGER_ARRAY)}
"""(held, requested) types a node takes as the same: integers for a declared double."""


def same_value(held, requested) -> bool:
    """The node holds the requested value (integers requested for a double parameter count, as
    the node accepts them)."""
    types = (held.type, requested.type)
    return (types[0] == types[1] or types in TAKEN_AS) and \
        parameter_value_to_python(held) == parameter_value_to_python(requested)
