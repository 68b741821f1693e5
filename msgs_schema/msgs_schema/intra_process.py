"""Intra-process delivery among the nodes of one container, as rclcpp's component containers do
it with ``use_intra_process_comms``.

Through the middleware, each message from one of the container's nodes to another is converted
from Python to C, written, taken and converted back, on the container's one thread: 27-41 us
per message for a 6-joint JointState (publish, take and dispatch in one process with
EventsExecutor; medians of two measurements on 2026-12-25), against 5.1 us for the copy that
replaces it here, four times per cycle of the plant -> trajectory -> controller -> plant loop.
With ``IntraProcess``:

- a publication reaches each of the container's subscriptions of its topic (same type,
  compatible QoS: a reliable subscription takes no best-effort publisher, a transient-local one
  no volatile publisher) as a Python object, its own copy (``copy_message``: the publisher may
  reuse its message, and a subscriber that changes its copy changes no other);
- it goes through the middleware only while a reader in another process is matched (a
  recorder, a probe, ``topic.sh echo``) or the publisher keeps samples for late joiners
  (transient local);
- the deliveries wait in one queue, in publication order, until the container's spin loop runs
  them between two executor calls (``deliver``); what a delivered callback publishes joins the
  queue's end, so a lockstep cycle runs in one ``deliver``, which returns after
  ``DELIVER_SLICE_S`` to let the executor serve timers, services and signals.

So that the middleware does not deliver the same message a second time, the container's DDS
participant ignores its own endpoints (Fast DDS's participant property
``fastdds.ignore_local_endpoints``, set in the profile ``participant_profile`` writes). Its
nodes' services still serve other processes (param.sh, the tests), but a node would get no
answer from a service of another node in the same container: none of the project's nodes calls
one.
Graph queries stay the middleware's (``count_subscribers`` counts the local nodes too);
``Publisher.get_subscription_count`` and ``Subscription.get_publisher_count`` add the local
ends to the middleware's matched count, as rclcpp's do.
"""
from __future__ import annotations

import os
import time
import xml.etree.ElementTree as ET
from collections import deque
from pathlib import Path
from typing import Callable, Optional, Sequence

from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription

IGNORE_LOCAL_ENDPOINTS = "fastdds.ignore_local_endpoints"
PROFILE_VARIABLES = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")
"""The environment variables Fast DDS 2.14 reads its XML profiles from (the first one set)."""
FASTDDS_XMLNS = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"
RMW = "rmw_fastrtps_cpp"
WITH_MESSAGE_INFO = Subscription.CallbackType.WithMessageInfo
DELIVER_SLICE_S = 0.005
"""Wall seconds ``deliver`` runs before it returns with deliveries still queued: at most this
long between two executor calls for a parameter set, a timer or a signal."""


# -- copies -------------------------------------------------------------------------------------
_COPIERS: dict = {}


def copy_message(msg):
    """A copy of the rosidl message ``msg`` that shares nothing mutable with it: nested messages
    copied, sequences and arrays copied, strings and numbers shared (measured 2026-12-25, the
    same minute: 5.1 us for a 6-joint JointState against 35 us for ``copy.deepcopy``; 8.2
    against 61 us for a Float64MultiArray of four labelled dimensions)."""
    cls = type(msg)
    copier = _COPIERS.get(cls)
    if copier is None:
        copier = _COPIERS[cls] = _copier(cls)
    return copier(msg)


def _copier(cls) -> Callable:
    """The copy of one message class, planned from its field types (rosidl's strings:
    ``std_msgs/Header`` a message, ``sequence<double>`` an array.array, ``double[36]`` a numpy
    array, ``sequence<std_msgs/MultiArrayDimension>`` a list of messages, ``string[]`` a list)."""
    plan = []
    for field, kind in cls.get_fields_and_field_types().items():
        nested = "<" in kind or "[" in kind
        if "/" in kind:
            plan.append((f"_{field}", _copy_messages if nested else copy_message))
        elif nested:
            fixed_numbers = ("[" in kind and "<" not in kind
                             and not kind.startswith(("string", "wstring")))
            plan.append((f"_{field}", _copy_array if fixed_numbers else _copy_sequence))
        else:
            plan.append((f"_{field}", None))  # numbers and strings are immutable
    plan += [(slot, None) for slot in cls.__slots__[len(plan):]]  # _check_fields

    def copy(msg):
        new = cls.__new__(cls)
        for slot, copy_value in plan:
            value = getattr(msg, slot)
            object.__setattr__(new, slot, value if copy_value is None else copy_value(value))
        return new
    return copy


def _copy_messages(items: list) -> list:
    return [copy_message(m) for m in items]


def _copy_array(values):
    return values.copy()  # a numpy array


def _copy_sequence(values):
    return values[:]  # an array.array or a list


# -- the participant ----------------------------------------------------------------------------
def participant_profile(source: Optional[Path]) -> str:
    """The Fast DDS XML profiles of ``source`` (None: none) with ``IGNORE_LOCAL_ENDPOINTS`` set in
    the default participant profile (one is added where there is none)."""
    ET.register_namespace("", FASTDDS_XMLNS)
    ns = f"{{{FASTDDS_XMLNS}}}"
    if source is None:
        root = ET.Element(f"{ns}dds")
    else:
        root = ET.parse(source).getroot()
        ns = root.tag[:root.tag.index("}") + 1] if root.tag.startswith("{") else ""
    profiles = root if root.tag == f"{ns}profiles" else root.find(f"{ns}profiles")
    if profiles is None:
        profiles = ET.SubElement(root, f"{ns}profiles")
    participant = next((p for p in profiles.findall(f"{ns}participant")
                        if p.get("is_default_profile") == "true"), None)
    if participant is None:
        participant = ET.SubElement(profiles, f"{ns}participant",
                                    profile_name="intra_process", is_default_profile="true")
    rtps = participant.find(f"{ns}rtps")
    if rtps is None:
        rtps = ET.SubElement(participant, f"{ns}rtps")
    policy = rtps.find(f"{ns}propertiesPolicy")
    if policy is None:
        policy = ET.SubElement(rtps, f"{ns}propertiesPolicy")
    properties = policy.find(f"{ns}properties")
    if properties is None:
        properties = ET.SubElement(policy, f"{ns}properties")
    for prop in properties.findall(f"{ns}property"):
        if prop.findtext(f"{ns}name") == IGNORE_LOCAL_ENDPOINTS:
            properties.remove(prop)
    prop = ET.SubElement(properties, f"{ns}property")
    ET.SubElement(prop, f"{ns}name").text = IGNORE_LOCAL_ENDPOINTS
    ET.SubElement(prop, f"{ns}value").text = "true"
    return ET.tostring(root, encoding="unicode")


def use_participant_profile(directory: Path) -> Path:
    """Write ``participant_profile`` of the profiles file the environment names into
    ``directory`` and point the environment at it: call before rclpy.init."""
    source = next((os.environ[v] for v in PROFILE_VARIABLES if os.environ.get(v)), None)
    path = directory / "intra_process_profile.xml"
    path.write_text(participant_profile(Path(source) if source else None))
    for variable in PROFILE_VARIABLES:
        os.environ[variable] = str(path)
    return path


def check_middleware(identifier: str) -> None:
    """ValueError unless the middleware can ignore a participant's own endpoints (Fast DDS)."""
    if identifier != RMW:
        raise ValueError(f"intra-process delivery needs {RMW} (it makes the participant ignore "
                         f"its own endpoints); this process runs {identifier}")


# -- delivery -----------------------------------------------------------------------------------
def _compatible(publisher_qos, subscription_qos) -> bool:
    """DDS's request-offered rule for reliability and durability (the enum values order them)."""
    return (publisher_qos.reliability <= subscription_qos.reliability
            and publisher_qos.durability <= subscription_qos.durability)


def _matched(pub, sub) -> bool:
    """Whether ``pub`` reaches ``sub``: the same topic and type, compatible QoS."""
    return (pub.topic_name == sub.topic_name and pub.msg_type is sub.msg_type
            and _compatible(pub.qos_profile, sub.qos_profile))


class IntraProcess:
    """The intra-process deliveries among ``nodes`` (see the module's docstring). Publishers and
    subscriptions a node makes later (a /clock subscription once use_sim_time is set) are taken
    in at the next publication."""

    def __init__(self, nodes: Sequence) -> None:
        self.nodes = list(nodes)
        self.queue: deque = deque()
        self.delivered: dict = {}
        """Deliveries per subscription so far (``summary`` adds them up by topic)."""
        # rclpy's Node keeps its endpoints in these lists (its properties are generators)
        self._lists = [(node._publishers, node._subscriptions) for node in self.nodes]
        self._sizes = (-1, -1)
        self._receivers: dict = {}
        self._senders: dict = {}
        self._update()

    def _update(self) -> None:
        """Take in the endpoints the nodes made since the last call: each publisher's local
        subscriptions (``_receivers``) and each subscription's count of local publishers
        (``_senders``), and the wrappers of the new ones."""
        publishers = subscriptions = 0
        for pubs, subs in self._lists:
            publishers += len(pubs)
            subscriptions += len(subs)
        if (publishers, subscriptions) == self._sizes:
            return
        self._sizes = (publishers, subscriptions)
        pubs = [pub for node in self.nodes for pub in node.publishers]
        subs = [sub for node in self.nodes for sub in node.subscriptions]
        self._receivers = {pub: [sub for sub in subs if _matched(pub, sub)] for pub in pubs}
        self._senders = {sub: sum(1 for pub in pubs if _matched(pub, sub)) for sub in subs}
        for sub in subs:
            if not hasattr(sub, "_middleware_publisher_count"):
                sub._middleware_publisher_count = sub.get_publisher_count
                sub.get_publisher_count = self._publisher_count(sub)
        for pub in pubs:
            if not hasattr(pub, "_middleware_publish"):
                pub._middleware_publish = pub.publish
                pub._middleware_subscription_count = pub.get_subscription_count
                pub.publish = self._publish(pub)
                pub.get_subscription_count = self._subscription_count(pub)

    def _publish(self, pub) -> Callable:
        keeps_history = pub.qos_profile.durability.name == "TRANSIENT_LOCAL"

        def publish(msg) -> None:
            if not isinstance(msg, (pub.msg_type, bytes)):  # as rclpy's publish refuses it
                raise TypeError(f"Expected {pub.msg_type}, got {type(msg)}")
            self._update()
            for sub in self._receivers[pub]:
                self.queue.append((sub, msg if isinstance(msg, bytes) else copy_message(msg)))
            if keeps_history or pub._middleware_subscription_count() > 0:
                pub._middleware_publish(msg)
        return publish

    def _subscription_count(self, pub) -> Callable:
        def count() -> int:
            self._update()
            return pub._middleware_subscription_count() + len(self._receivers[pub])
        return count

    def _publisher_count(self, sub) -> Callable:
        def count() -> int:
            self._update()
            return sub._middleware_publisher_count() + self._senders[sub]
        return count

    def deliver(self) -> None:
        """Run the queued deliveries in order, and those they queue, for up to
        ``DELIVER_SLICE_S``."""
        queue = self.queue
        if not queue:
            return
        end = time.monotonic() + DELIVER_SLICE_S
        while queue:
            sub, msg = queue.popleft()
            self.delivered[sub] = self.delivered.get(sub, 0) + 1
            if sub.raw and not isinstance(msg, bytes):
                msg = serialize_message(msg)
            elif not sub.raw and isinstance(msg, bytes):
                msg = deserialize_message(msg, sub.msg_type)
            if sub._callback_type is WITH_MESSAGE_INFO:
                now = time.time_ns()
                sub.callback(msg, {"source_timestamp": now, "received_timestamp": now})
            else:
                sub.callback(msg)
            if time.monotonic() > end:
                return

    def summary(self) -> str:
        """``intra-process deliveries: TOPIC N, ...`` (the container logs it at its end)."""
        by_topic: dict = {}
        for sub, n in self.delivered.items():
            by_topic[sub.topic_name] = by_topic.get(sub.topic_name, 0) + n
        return "intra-process deliveries: " + (", ".join(
            f"{topic} {n}" for topic, n in sorted(by_topic.items())) or "none")
