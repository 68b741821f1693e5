"""bag_recorder: record topics as raw CDR into a rosbag2 directory (MCAP storage, metadata.yaml).

Every message is written as it arrived on the wire (``raw=True`` subscriptions), stamped with its
receive time (wall clock, ns), as ``ros2 bag record`` does; the time is the middleware's
``received_timestamp``, when the message reached the recorder, not when the recorder got to it, so
the bag keeps the order of arrival across topics even while the recorder lags (a replayed lockstep
run keeps its order). The sim time of a sample is in the message itself (header stamp, or the
layout's ``stamp``).

The project's topics have known types and are subscribed at start-up, so a recorder started before
the plant misses nothing once discovery has matched it with the publishers; other topics are
subscribed as soon as discovery sees them. Each topic's
connection (definition from the rosbags ROS 2 Jazzy typestore, RIHS01 hash, the publishers'
offered QoS) is registered at its first message; a topic that never carried one is listed with
0 messages. On SIGINT or SIGTERM the recorder takes what has already arrived, then finalises
(``on_stop``, run by ``msgs_schema.runtime.run_node``, whose loop it spins in); ``--help`` prints
this text and records nothing.

The recorder spins on rclpy's EventsExecutor (C++ dispatch: rclpy's Python executors rebuild a
wait set of every entity for each message, which cost 2.2 ms of CPU per lockstep cycle). That
executor passes a raw subscription's message info only to a callback registered as taking it;
rclpy 7.1 hands it as one ``(data, info)`` tuple where the Python executors pass two arguments,
so ``on_message`` takes either. The EventsExecutor takes as many messages as the middleware
announced in one event, and under load (a lockstep run at 250 cycles/s, both cores busy) some
stayed in the queues unannounced: 158 of 10001 states were still there when the bag closed. So
each callback also takes what else waits in its subscription's queue, and the drain at the end
takes every queue empty.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
import sys
import time
from pathlib import Path
from typing import Iterable, Optional

from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterEvent
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from msgs_schema import qos, rclpy_compat, topics
from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.runtime import run_node

METADATA_VERSION = 8
"""rosbag2 metadata version 8 (QoS profiles as a YAML string): read by Iron, Jazzy and later."""


class BagWriter:
    """A new rosbag2 directory with MCAP storage holding serialized messages of named topics.

    ``add_topic`` registers a topic (definition and RIHS01 hash from the typestore); ``write``
    appends one message; ``close`` writes the MCAP summary and metadata.yaml.
    """

    def __init__(self, path: Path | str, store: Stores = Stores.ROS2_JAZZY):
        self.path = Path(path)
        self.typestore = get_typestore(store)
        self._writer = Writer(self.path, version=METADATA_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {}
        self.counts: dict[str, int] = {}

    def __contains__(self, topic: str) -> bool:
        return topic in self._connections

    def knows(self, msgtype: str) -> bool:
        """Whether the typestore has the definition of ``msgtype`` (pkg/msg/Type)."""
        return msgtype in self.typestore.types

    def add_topic(self, topic: str, msgtype: str, offered_qos: Iterable[Qos] = ()) -> str:
        """Register ``topic``; returns the RIHS01 hash of its type."""
        msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        rihs01 = self.typestore.hash_rihs01(msgtype)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=rihs01, offered_qos_profiles=list(offered_qos)
        )
        self.counts[topic] = 0
        return rihs01

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        self._writer.write(self._connections[topic], log_time_ns, data)
        self.counts[topic] += 1

    def set_custom_data(self, key: str, value: str) -> None:
        self._writer.set_custom_data(key, value)

    def close(self) -> None:
        self._writer.close()


def _qos_time(duration) -> QosTime:
    ns = duration.nanoseconds
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def offered_qos(profile: QoSProfile) -> Qos:
    """A publisher's QoS as rosbag2 metadata stores it (same enum values as rmw)."""
    return Qos(
        QosHistory(profile.history.value),
        profile.depth,
        QosReliability(profile.reliability.value),
        QosDurability(profile.durability.value),
        _qos_time(profile.deadline),
        _qos_time(profile.lifespan),
        QosLiveliness(profile.liveliness.value),
        _qos_time(profile.liveliness_lease_duration),
        profile.avoid_ros_namespace_conventions,
    )


def default_output() -> str:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS``, the name ``ros2 bag record`` gives."""
    return time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")


SPECS = (
    ParameterSpec(
        "output", "string", "",
        "bag directory to create (refused if it exists); empty: rosbag2_<date>-<time>",
        read_only=True,
    ),
    ParameterSpec(
        "topics", "string_array", list(topics.TOPIC_TYPES),
        "topics to record; the project's have known types, others are discovered",
        read_only=True,
        check=lambda v: None if len(v) else "topics: at least one topic to record",
    ),
    ParameterSpec(
        "depth", "integer", 10000,
        "keep-last depth of each (reliable) subscription: messages held while the recorder is busy",
        low=1, high=100000, read_only=True,
    ),
    ParameterSpec(
        "expect_publishers", "string", "",
        "comma-separated topics: once each has a matched publisher, log 'publishers matched' "
        "(an experiment starts its lockstep plant only then, so nothing is lost at the start)",
        read_only=True,
    ),
    ParameterSpec(
        "expect_parameters", "string", "",
        "comma-separated nodes (e.g. /trajectory,/controller,/plant): /joint_states is subscribed "
        "only once each one's parameters are recorded and every expect_publishers topic has a "
        "matched publisher, then 'ready' is logged (a lockstep plant with "
        "wait_for_node:=/bag_recorder starts its loop only then); '' subscribes at once",
        read_only=True,
    ),
    ParameterSpec(
        "discovery_period", "double", 0.1,
        "seconds between graph look-ups for topics not yet subscribed",
        low=0.01, high=10.0, read_only=True,
    ),
)


SNAPSHOT_DELAY_S = 0.5
"""Wall seconds between a node's appearance in the graph and its parameter snapshot."""
SNAPSHOT_RETRY_S = 1.0
"""Wall seconds before an unanswered parameter snapshot request is sent again."""


@dataclass
class _Snapshot:
    """The parameter snapshot of one node: its client, when to ask (again), whether done."""

    client: AsyncParameterClient
    retry_at: float = 0.0
    done: bool = False


class BagExistsError(ValueError):
    """The output directory exists: a bag is never overwritten (the process exits 1)."""

    exit_code = 1


class BagRecorder(Node):
    """Subscribes to the ``topics`` parameter's topics and writes what arrives to a BagWriter."""

    def __init__(self):
        super().__init__("bag_recorder")
        self.params = ParameterSet(self, SPECS)
        self._read_expectations()
        output = Path(self.params["output"] or default_output())
        if output.exists():
            raise BagExistsError(
                f"output {output} exists already: not overwriting a bag "
                "(give another output or remove it)"
            )
        self.bag = BagWriter(output)
        self.bag.set_custom_data(
            "log_time", "wall time (ns) each message reached the recorder; sim time is in the messages"
        )
        self.received = 0
        self._types: dict[str, str] = {}
        self._recording = []  # (subscription, record); Node keeps its own _subscriptions
        self._qos = QoSProfile(
            history=qos.LOOP.history, depth=self.params["depth"],
            reliability=qos.LOOP.reliability, durability=qos.LOOP.durability,
        )
        self._pending = []
        for name in self.params["topics"]:
            msgtype = topics.TOPIC_TYPES.get(self.resolve_topic_name(name, only_expand=True))
            if msgtype is None:
                self._pending.append(self.resolve_topic_name(name))
            elif self.resolve_topic_name(name) != self._held:
                self._subscribe(self.resolve_topic_name(name), msgtype, self._qos)
        if self._pending:
            self._discovery = self.create_timer(self.params["discovery_period"], self._discover)
        self._publishers_matched = not self._expected
        if self._expected:
            self._expect_timer = self.create_timer(self.params["discovery_period"],
                                                   self._check_expected)
        self._snapshots: dict[str, _Snapshot] = {}
        if topics.PARAMETER_EVENTS in self._types:
            self.create_timer(self.params["discovery_period"], self._snapshot_new_nodes)
        if self._awaited_nodes:
            self._ready_timer = self.create_timer(self.params["discovery_period"],
                                                  self._check_ready)
        self.get_logger().info(
            f"recording {sorted(self._types)} into {output}"
            + (f"; waiting for {self._pending}" if self._pending else "")
            + (f"; {self._held} once the parameters of {', '.join(self._awaited_nodes)} are "
               "recorded" if self._held else "")
        )

    def _read_expectations(self) -> None:
        """``expect_parameters`` and ``expect_publishers``, refused (ValueError) where they could
        never be met, before anything is created."""
        self._awaited_nodes = ["/" + n.strip().lstrip("/")
                               for n in self.params["expect_parameters"].split(",") if n.strip()]
        recorded = [self.resolve_topic_name(name) for name in self.params["topics"]]
        if self._awaited_nodes and topics.PARAMETER_EVENTS not in recorded:
            raise ValueError(f"expect_parameters needs {topics.PARAMETER_EVENTS} among the "
                             "topics: the parameters are recorded there")
        held = self.resolve_topic_name(topics.JOINT_STATES)
        self._held = held if self._awaited_nodes and held in recorded else None
        """/joint_states, while the recorder waits for expect_parameters (and expect_publishers)."""
        self._expected = [self.resolve_topic_name(t.strip())
                          for t in self.params["expect_publishers"].split(",") if t.strip()]
        if self._held in self._expected:
            raise ValueError(f"expect_publishers: {self._held} is subscribed only after "
                             "expect_parameters, so its publisher cannot be expected before")

    def _subscribe(self, topic: str, msgtype: str, profile: QoSProfile) -> None:
        """Subscribe to ``topic`` (resolved, remappings applied) for raw CDR."""
        package, kind, type_name = msgtype.split("/")
        try:
            msg_class = getattr(importlib.import_module(f"{package}.{kind}"), type_name)
        except (ImportError, AttributeError):
            msg_class = None
        if msg_class is None or not self.bag.knows(msgtype):
            where = "the rosbags typestore" if msg_class else "this Python environment"
            self.get_logger().error(f"{topic} not recorded: type {msgtype} is unknown to {where}")
            return
        record = self._recorder(topic)

        def on_message(data, info: Optional[dict] = None) -> None:
            if info is None:  # EventsExecutor: one (data, info) tuple
                data, info = data
            record(data, info)
            self._take(sub, record)

        sub = self.create_subscription(msg_class, topic, on_message, profile, raw=True)
        # with its message info (received_timestamp); see the module docstring
        rclpy_compat.with_message_info(sub)
        self._recording.append((sub, record))
        self._types[topic] = msgtype

    def _recorder(self, topic: str):
        bag = self.bag

        def record(data: bytes, info: dict) -> None:
            if topic not in bag:
                self._register(topic)
            bag.write(topic, info.get("received_timestamp") or time.time_ns(), data)
            self.received += 1

        return record

    @staticmethod
    def _take(sub, record) -> None:
        """Record every message waiting in ``sub``'s queue (as the executor takes them)."""
        while (taken := rclpy_compat.take(sub)) is not None:
            record(*taken)

    def _register(self, topic: str) -> None:
        """Add ``topic`` to the bag with the QoS its publishers offer."""
        offered = self.get_publishers_info_by_topic(topic)
        rihs01 = self.bag.add_topic(
            topic, self._types[topic], [offered_qos(p.qos_profile) for p in offered]
        )
        for p in offered:
            if str(p.topic_type_hash) != rihs01:
                self.get_logger().warning(
                    f"{topic}: publisher {p.node_name} sends type hash {p.topic_type_hash}, "
                    f"the bag's definition is {rihs01}"
                )

    def _check_expected(self) -> None:
        """Log 'publishers matched' once every expected topic has a matched publisher."""
        matched = {sub.topic_name for sub, _ in self._recording if sub.get_publisher_count() > 0}
        if all(t in matched for t in self._expected):
            self._expect_timer.cancel()
            self._publishers_matched = True
            self.get_logger().info(f"publishers matched on {', '.join(self._expected)}")

    def _check_ready(self) -> None:
        """Once the expected publishers are matched and the parameters of every node of
        ``expect_parameters`` recorded: subscribe the held /joint_states and log 'ready'."""
        if not self._publishers_matched or not all(
                name in self._snapshots and self._snapshots[name].done
                for name in self._awaited_nodes):
            return
        self._ready_timer.cancel()
        self.get_logger().info(
            f"ready: parameters of {', '.join(self._awaited_nodes)} recorded"
            + (f"; recording {self._held}" if self._held else ""))
        if self._held is not None:
            self._subscribe(self._held, topics.TOPIC_TYPES[topics.JOINT_STATES], self._qos)
            # and 'publishers matched on /joint_states' once its reader counts a publisher
            self._expected = [self._held]
            self._expect_timer = self.create_timer(self.params["discovery_period"],
                                                   self._check_expected)

    def _snapshot_new_nodes(self) -> None:
        """Every node that appears gets one /parameter_events message in the bag holding all its
        parameters as ``new_parameters``, and a log line 'parameters of NODE recorded': a node
        declares its parameters before the recorder can have matched its /parameter_events
        publisher, so without the snapshot the settings of a run would be missing from its bag.
        Later changes are recorded as the nodes publish them.

        The snapshot is taken SNAPSHOT_DELAY_S after the node appears (its constructor declares
        the parameters after the node exists); a request unanswered for SNAPSHOT_RETRY_S is sent
        again (one sent while the reply path is still being matched is lost). A lockstep loop
        flooding the subscriptions was seen to delay this timer by 10 s, so the experiments name
        every node of the loop, the plant included, in ``expect_parameters``: the recorder
        subscribes /joint_states, and so lets the plant's start gate open, only after their
        snapshots (scripts/experiments/lib.sh).
        """
        me = self.get_fully_qualified_name()
        for name, namespace in self.get_node_names_and_namespaces():
            full = namespace.rstrip("/") + "/" + name
            if full != me and full not in self._snapshots:
                # a node is in the graph before its constructor has declared its parameters
                client = AsyncParameterClient(self, full)
                self._snapshots[full] = _Snapshot(client, retry_at=time.monotonic() + SNAPSHOT_DELAY_S)
        now = time.monotonic()
        for full, snap in self._snapshots.items():
            if snap.done or now < snap.retry_at or not snap.client.services_are_ready():
                continue
            snap.retry_at = now + SNAPSHOT_RETRY_S
            snap.client.list_parameters(callback=lambda f, n=full: self._on_list(f, n))

    def _on_list(self, future, node_name: str) -> None:
        snap = self._snapshots[node_name]
        if snap.done or future.result() is None:
            return
        names = list(future.result().result.names)
        snap.client.get_parameters(names, callback=lambda f: self._on_values(f, node_name, names))

    def _on_values(self, future, node_name: str, names: list[str]) -> None:
        snap = self._snapshots[node_name]
        if snap.done or future.result() is None:
            return
        snap.done = True
        event = ParameterEvent(node=node_name, stamp=self.get_clock().now().to_msg())
        event.new_parameters = [ParameterMsg(name=n, value=v)
                                for n, v in zip(names, future.result().values)]
        self._recorder(topics.PARAMETER_EVENTS)(self._exact_cdr(event, "rcl_interfaces/msg/ParameterEvent"), {})
        self.get_logger().info(f"parameters of {node_name} recorded")

    def _exact_cdr(self, msg, msgtype: str) -> bytes:
        """``serialize_message`` of a message built here, cut to its CDR size.

        For a ParameterEvent built in Python, rclpy's serialize_message returns a buffer longer
        than the message (8 bytes for a one-parameter event, more for larger ones; what DDS
        sends is the message), and rosbags refuses it ("CDR message size mismatch"); the
        longest prefix rosbags reads back is the message. A few snapshots a run: a linear scan
        is cheap."""
        data = serialize_message(msg)
        for extra in range(len(data)):
            try:
                self.bag.typestore.deserialize_cdr(data[:len(data) - extra], msgtype)
            except Exception:  # rosbags raises several kinds for a wrong size
                continue
            return data[:len(data) - extra] if extra else data
        raise ValueError(f"{msgtype}: cannot cut the serialized message to a size rosbags reads")

    def _discover(self) -> None:
        graph = dict(self.get_topic_names_and_types())
        for topic in [t for t in self._pending if t in graph]:
            msgtype = graph[topic][0]
            if len(graph[topic]) > 1:
                self.get_logger().warning(
                    f"{topic} has several types {graph[topic]}: recording {msgtype}")
            publishers = self.get_publishers_info_by_topic(topic)
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
            profile = self._qos if reliable else QoSProfile(
                depth=self._qos.depth, reliability=ReliabilityPolicy.BEST_EFFORT
            )
            self._subscribe(topic, msgtype, profile)
            self._pending.remove(topic)
            self.get_logger().info(f"recording {topic} ({msgtype})")
        if not self._pending:
            self._discovery.cancel()

    def drain(self, executor, max_seconds: float = 2.0) -> None:
        """Take the messages that have already arrived (until 0.1 s passes without one)."""
        deadline = time.monotonic() + max_seconds
        quiet_since = time.monotonic()
        while time.monotonic() < deadline and time.monotonic() - quiet_since < 0.1:
            before = self.received
            executor.spin_once(timeout_sec=0.02)
            for sub, record in self._recording:
                self._take(sub, record)
            if self.received != before:
                quiet_since = time.monotonic()

    def on_stop(self, executor) -> None:
        """``runtime.run_node``'s hook once its loop ends (SIGINT, SIGTERM): take what has
        arrived, then finalise the bag."""
        try:
            self.drain(executor)
        finally:
            self.finish()

    def finish(self) -> dict[str, int]:
        """List the topics that carried no message, write the summary and metadata.yaml."""
        for topic, msgtype in self._types.items():
            if topic not in self.bag:
                self.bag.add_topic(topic, msgtype)
        self.bag.close()
        self.get_logger().info(f"closed {self.bag.path}: {self.bag.counts}")
        return self.bag.counts


def main(args: Optional[list[str]] = None) -> int:
    return run_node(BagRecorder, args)


if __name__ == "__main__":
    sys.exit(main())
