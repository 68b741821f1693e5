"""The rclpy internals the project uses, in one place, with a version check and a fallback.

rclpy (Jazzy) has no public API for five things the nodes and tests need:

- the command-line parameter overrides before they are declared (``Node._parameter_overrides``),
  so that ``-p kd:=50`` is taken where a double is declared (``parameters.ParameterSet``);
  fallback: none seen, an integer override of a double is then refused by rclpy as a type
  mismatch (the run-time sets still coerce, through the public pre-set callback);
- taking the messages waiting in a subscription's queue in one callback
  (``Subscription.handle.take_message``, the bag recorder's and live_view's drain); fallback:
  nothing is taken early, the executor delivers each message to the callback as usual;
- a subscription that no executor dispatches (``rclpy_implementation.Subscription``, made as
  ``Node.create_subscription`` makes it but not registered with the node: live_view's newest
  sample of a loop topic, taken once per tick); no fallback: it raises, naming it;
- a raw subscription's callback with its message info (``Subscription._callback_type``, the
  recorder's received timestamps); no fallback: ``with_message_info`` raises, naming it;
- the publisher of a node's own /parameter_events (``Node._parameter_event_publisher``), whose
  ``wait_for_all_acked`` tells that a parameter change has reached every reader (the recorder
  test dates a change at an exact step with it); no fallback: it raises, naming it.

The per-node state of ``ParameterSet`` (the specs every ParameterSet of a node shares in its one
pre-set callback) is kept here in a weak mapping instead of an attribute patched onto the node.
``check()`` names the rclpy version these were checked against when another one is installed
(each node logs it at start-up, ``runtime.run_node``).
"""
from __future__ import annotations

import weakref
from importlib import metadata
from typing import Any, Callable, Optional

TESTED_RCLPY = "7.1.6"
"""rclpy version (ros-jazzy-rclpy wheel) the internals above were checked against."""

_per_node: "weakref.WeakKeyDictionary[Any, dict]" = weakref.WeakKeyDictionary()


def rclpy_version() -> Optional[str]:
    """The installed rclpy's version (None where its distribution is not found)."""
    for name in ("ros-jazzy-rclpy", "rclpy"):
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return None


def check() -> Optional[str]:
    """A warning when the installed rclpy differs from ``TESTED_RCLPY`` in major or minor
    version (the fallbacks then take over where an internal has gone), else None."""
    installed = rclpy_version()
    if installed is None or installed.split(".")[:2] == TESTED_RCLPY.split(".")[:2]:
        return None
    return (f"rclpy {installed}: the project's use of rclpy internals (msgs_schema.rclpy_compat) "
            f"was checked against {TESTED_RCLPY}; the fallbacks apply where one is missing")


def parameter_overrides(node) -> dict:
    """The node's command-line and params-file overrides, name -> rclpy Parameter, as a
    mutable mapping (rclpy declares from it); {} where rclpy keeps none there."""
    overrides = getattr(node, "_parameter_overrides", None)
    return overrides if isinstance(overrides, dict) else {}


def node_state(node, key: str, factory: Callable[[], Any]) -> tuple[Any, bool]:
    """(the value of ``key`` kept for ``node``, True when it was just made by ``factory``)."""
    state = _per_node.setdefault(node, {})
    if key in state:
        return state[key], False
    state[key] = factory()
    return state[key], True


def take(subscription, raw: bool = True) -> Optional[tuple]:
    """The next message waiting in ``subscription``'s queue, as (message, info), or None when
    there is none or rclpy offers no take."""
    handle = getattr(subscription, "handle", None)
    take_message = getattr(handle, "take_message", None)
    if take_message is None:
        return None
    with handle:
        return take_message(subscription.msg_type, raw)


def with_message_info(subscription) -> None:
    """Make ``subscription``'s callback take (message, info); RuntimeError where this rclpy
    has no way to."""
    from rclpy.subscription import Subscription

    kind = getattr(getattr(Subscription, "CallbackType", None), "WithMessageInfo", None)
    if kind is None or not hasattr(subscription, "_callback_type"):
        raise RuntimeError(f"rclpy {rclpy_version()}: no Subscription._callback_type to deliver "
                           f"the message info (checked against {TESTED_RCLPY})")
    subscription._callback_type = kind


def unregistered_subscription(node, msg_type, topic: str, qos_profile):
    """The rclpy C subscription of ``topic`` on ``node``, not registered with the node (no
    executor sees it; its messages are taken with ``take``); RuntimeError where this rclpy has
    no such constructor. Destroy it with ``destroy_unregistered``."""
    try:
        from rclpy.impl.implementation_singleton import rclpy_implementation
        make = rclpy_implementation.Subscription
    except (ImportError, AttributeError):
        raise RuntimeError(f"rclpy {rclpy_version()}: no rclpy_implementation.Subscription "
                           f"(checked against {TESTED_RCLPY})") from None
    with node.handle:
        return make(node.handle, msg_type, topic, qos_profile.get_c_qos_profile())


def destroy_unregistered(handle) -> None:
    """Destroy a subscription of ``unregistered_subscription`` once nothing uses it."""
    handle.destroy_when_not_in_use()


def parameter_event_publisher(node):
    """The publisher of ``node``'s /parameter_events; RuntimeError where this rclpy keeps none
    where it was checked."""
    publisher = getattr(node, "_parameter_event_publisher", None)
    if publisher is None:
        raise RuntimeError(f"rclpy {rclpy_version()}: no Node._parameter_event_publisher "
                           f"(checked against {TESTED_RCLPY})")
    return publisher
