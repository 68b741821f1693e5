"""Read a rosbag2 directory back into numpy arrays per topic, without rclpy.

Messages are decoded with the rosbags ROS 2 Jazzy typestore. Float64MultiArray topics decode with
the labelled layout they declare (msgs_schema.layouts); a message that does not match its topic's
first layout, or a joint state whose names or array lengths differ from the first, is dropped and
counted. Times: ``log_time`` is the recorder's receive time (ns); ``t`` is the sim time in the
message (JointState header stamp, a layout's ``stamp`` field).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

from msgs_schema import topics
from msgs_schema.layouts import Layout, SchemaError, stamp_seconds


_PARAMETER_VALUE_FIELDS = {
    1: "bool_value", 2: "integer_value", 3: "double_value", 4: "string_value",
    5: "byte_array_value", 6: "bool_array_value", 7: "integer_array_value",
    8: "double_array_value", 9: "string_array_value",
}
"""rcl_interfaces/msg/ParameterType -> the ParameterValue field holding the value (0: not set)."""


@dataclass
class JointStateSeries:
    """sensor_msgs/JointState messages, one row each; a missing array is NaN."""

    log_time: np.ndarray
    t: np.ndarray
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    dropped: int = 0


@dataclass
class ArraySeries:
    """Float64MultiArray messages of one layout: ``fields[label]`` has one row per message.

    A message without layout (an effort command) has the single field ``data``.
    """

    log_time: np.ndarray
    layout: Layout
    fields: dict[str, np.ndarray]
    dropped: int = 0

    @property
    def t(self) -> np.ndarray:
        """The ``stamp`` field (sim time, s)."""
        return self.fields["stamp"][:, 0]


@dataclass(frozen=True)
class ParameterRecord:
    """One parameter of a /parameter_events message; ``kind`` is new, changed or deleted.

    ``time`` is the sim time of the last /joint_states received before the event (NaN if none);
    ``stamp`` the event's own stamp (node clock: sim time where the node uses it).
    """

    time: float
    log_time: int
    stamp: float
    node: str
    name: str
    value: Any
    kind: str


def parameter_value(value) -> Any:
    """Python value of an rcl_interfaces/msg/ParameterValue (None when not set)."""
    name = _PARAMETER_VALUE_FIELDS.get(int(value.type))
    if name is None:
        return None
    v = getattr(value, name)
    return v.tolist() if isinstance(v, np.ndarray) else (list(v) if isinstance(v, list) else v)


@dataclass
class Bag:
    """All messages of a bag as raw CDR, decoded per topic on demand."""

    path: Path
    types: dict[str, str]
    counts: dict[str, int]
    message_count: int
    raw: dict[str, list[tuple[int, bytes]]] = field(repr=False)

    def __post_init__(self):
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.undecodable: dict[str, int] = {}

    def decoded(self, topic: str) -> list[tuple[int, object]]:
        """(log_time, message) of ``topic`` in log-time order, without the messages that are not
        valid CDR of the topic's type (counted in ``undecodable``); KeyError if not in the bag."""
        if topic not in self.types:
            raise KeyError(f"{self.path}: no topic {topic} (topics: {sorted(self.types)})")
        msgtype, out, bad = self.types[topic], [], 0
        for t, data in self.raw[topic]:
            try:
                out.append((t, self.typestore.deserialize_cdr(data, msgtype)))
            except SerdeError:
                bad += 1
        self.undecodable[topic] = bad
        return out

    def joint_states(self, topic: str = topics.JOINT_STATES) -> JointStateSeries:
        msgs = self.decoded(topic)
        names = tuple(msgs[0][1].name) if msgs else ()
        n = len(names)
        rows, dropped = [], 0
        for log_time, m in msgs:
            arrays = (m.position, m.velocity, m.effort)
            if tuple(m.name) != names or any(len(a) not in (0, n) for a in arrays):
                dropped += 1
                continue
            rows.append((log_time, stamp_seconds(m.header.stamp),
                         *(a if len(a) == n else np.full(n, np.nan) for a in arrays)))
        log_time, t, q, dq, effort = (list(c) for c in zip(*rows)) if rows else ([],) * 5
        return JointStateSeries(
            log_time=np.array(log_time, dtype=np.int64), t=np.array(t, dtype=float), names=names,
            position=np.array(q, dtype=float).reshape(len(rows), n),
            velocity=np.array(dq, dtype=float).reshape(len(rows), n),
            effort=np.array(effort, dtype=float).reshape(len(rows), n), dropped=dropped,
        )

    def arrays(self, topic: str) -> ArraySeries:
        """A Float64MultiArray topic decoded with the layout its first message declares."""
        msgs = self.decoded(topic)
        layout = Layout.of(msgs[0][1]) if msgs else Layout(())
        plain = not layout.fields
        if plain:
            width = len(msgs[0][1].data) if msgs else 0
            layout = Layout((("data", width),))
        log_times, rows, dropped = [], [], 0
        for log_time, m in msgs:
            try:
                if plain:
                    data = np.asarray(m.data, dtype=float)
                    if m.layout.dim or data.size != width:
                        raise SchemaError(f"{data.size} values where the first message had {width}")
                    rows.append({"data": data})
                else:
                    rows.append(layout.decode(m))
                log_times.append(log_time)
            except SchemaError:
                dropped += 1
        fields = {
            label: np.array([r[label] for r in rows], dtype=float).reshape(len(rows), size)
            for label, size in layout.fields
        }
        return ArraySeries(np.array(log_times, dtype=np.int64), layout, fields, dropped)

    def sim_time_at(self, log_time: np.ndarray, topic: str = topics.JOINT_STATES) -> np.ndarray:
        """Stamp of the last ``topic`` joint state received at or before each ``log_time``."""
        log_time = np.asarray(log_time, dtype=np.int64)
        if topic not in self.types:
            return np.full(log_time.shape, np.nan)
        js = self.joint_states(topic)
        i = np.searchsorted(js.log_time, log_time, side="right") - 1
        return np.where(i >= 0, js.t[np.maximum(i, 0)] if js.t.size else np.nan, np.nan)

    def parameter_events(self, topic: str = topics.PARAMETER_EVENTS) -> list[ParameterRecord]:
        """Every parameter declared, changed or deleted, in the order the events arrived."""
        if topic not in self.types:
            return []
        msgs = self.decoded(topic)
        times = self.sim_time_at([t for t, _ in msgs])
        out = []
        for (log_time, m), t in zip(msgs, times):
            for kind, params in (("new", m.new_parameters), ("changed", m.changed_parameters),
                                 ("deleted", m.deleted_parameters)):
                out.extend(
                    ParameterRecord(float(t), log_time, stamp_seconds(m.stamp), m.node, p.name,
                                    parameter_value(p.value), kind)
                    for p in params
                )
        return out


def read_bag(path: Path | str) -> Bag:
    """Read every message of the rosbag2 directory ``path``."""
    path = Path(path)
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        raw: dict[str, list[tuple[int, bytes]]] = {topic: [] for topic in types}
        for connection, log_time, data in reader.messages():
            raw[connection.topic].append((log_time, bytes(data)))
        counts = {topic: info.msgcount for topic, info in reader.topics.items()}
        total = reader.message_count
    for messages in raw.values():
        messages.sort(key=lambda m: m[0])  # stable: ties keep the storage order
    return Bag(path, types, counts, total, raw)


def seconds_array_ns(t: np.ndarray) -> np.ndarray:
    """Sim times in seconds as integer nanoseconds (exact for stamps made from sec/nanosec):
    ``msgs_schema.lockstep.seconds_ns`` of each."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def pair_by_stamp(t_a: np.ndarray, t_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j) with t_a[i] == t_b[j], in stamp order; a repeated stamp counts once (first)."""
    ua, ia = np.unique(seconds_array_ns(t_a), return_index=True)
    ub, ib = np.unique(seconds_array_ns(t_b), return_index=True)
    _, ja, jb = np.intersect1d(ua, ub, assume_unique=True, return_indices=True)
    return ia[ja], ib[jb]

