"""JSON schemas and JSON encoding of the topics live_view relays to Foxglove (no rclpy).

A Foxglove channel carries JSON messages described by a JSON schema, so that a Plot panel
addresses a value by name. Each labelled field of a project layout (``msgs_schema.layouts``)
becomes a named field: ``stamp`` a number (sim seconds), every other field an array of numbers
(its size is the layout's), so ``/controller/state.position_error[0]`` is joint 1's q - q_d.

``Relayed`` describes one topic: its JSON schema and ``encode(msg) -> dict``; ``encode`` raises
``SchemaError`` on a message that does not match (wrong labels, sizes, NaN or Inf), which the node
drops and counts.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Callable

import numpy as np

from msgs_schema import topics
from msgs_schema.lockstep import seconds_ns
from msgs_schema.layouts import (
    CONTROLLER_STATE_FIELDS,
    PLANT_STATUS_LAYOUT,
    Layout,
    SchemaError,
    check_values,
    stamp_seconds,
)

REFERENCE_FIELDS = ("stamp", "position", "velocity", "acceleration")
"""The labels of ``msgs_schema.layouts.reference_layout``."""
PLANT_STATUS_FIELDS = tuple(label for label, _ in PLANT_STATUS_LAYOUT.fields)

NUMBER = {"type": "number"}
NUMBERS = {"type": "array", "items": NUMBER}
STRINGS = {"type": "array", "items": {"type": "string"}}


@dataclass(frozen=True)
class Relayed:
    """One relayed topic: the schema Foxglove is told, and how a message becomes JSON."""

    topic: str
    schema_name: str
    schema: dict
    encode: Callable[[object], dict]

    def schema_text(self) -> str:
        return json.dumps(self.schema)

    def sim_time_ns(self, fields: dict) -> int:
        """The message's sim time in ns (its log time on the channel)."""
        return seconds_ns(fields["stamp"])


def layout_schema(title: str, labels) -> dict:
    """JSON schema of a layout: ``stamp`` a number, each other label an array of numbers."""
    return {
        "title": title,
        "type": "object",
        "properties": {label: NUMBER if label == "stamp" else NUMBERS for label in labels},
        "required": list(labels),
    }


def layout_encoder(labels) -> Callable[[object], dict]:
    """Float64MultiArray -> dict of its fields, the message's own layout (``Layout.of``) checked
    to have exactly ``labels`` in order with a one-value ``stamp``."""
    labels = tuple(labels)

    def encode(msg) -> dict:
        layout = Layout.of(msg)
        got = tuple(label for label, _ in layout.fields)
        if got != labels:
            raise SchemaError(f"labels {got} differ from the expected {labels}")
        fields = layout.decode(msg)  # sizes and finiteness
        if fields["stamp"].size != 1:
            raise SchemaError(f"stamp has {fields['stamp'].size} values, not 1")
        return {label: float(v[0]) if label == "stamp" else v.tolist()
                for label, v in fields.items()}

    return encode


JOINT_STATE_SCHEMA = {
    "title": "sensor_msgs/msg/JointState",
    "type": "object",
    "properties": {"stamp": NUMBER, "name": STRINGS, "position": NUMBERS,
                   "velocity": NUMBERS, "effort": NUMBERS},
    "required": ["stamp", "name", "position", "velocity", "effort"],
}


def encode_joint_state(msg) -> dict:
    """sensor_msgs/JointState -> ``stamp`` (header, sim s), ``name``, ``position``, ``velocity``,
    ``effort`` (each empty or one value per name, finite)."""
    out = {"stamp": stamp_seconds(msg.header.stamp), "name": list(msg.name)}
    for field in ("position", "velocity", "effort"):
        values = np.asarray(getattr(msg, field), dtype=float)
        if values.size not in (0, len(msg.name)):
            raise SchemaError(f"{field} has {values.size} values for {len(msg.name)} names")
        check_values(values, field, np.inf)
        out[field] = values.tolist()
    return out


PARAMETER_VALUE_FIELDS = {
    1: "bool_value", 2: "integer_value", 3: "double_value", 4: "string_value",
    5: "byte_array_value", 6: "bool_array_value", 7: "integer_array_value",
    8: "double_array_value", 9: "string_array_value",
}
"""rcl_interfaces/ParameterType -> the ParameterValue field holding the value (0: not set)."""

PARAMETER_LIST = {
    "type": "array",
    "items": {"type": "object", "properties": {"name": {"type": "string"}, "value": {}}},
}
PARAMETER_EVENT_SCHEMA = {
    "title": "rcl_interfaces/msg/ParameterEvent",
    "type": "object",
    "properties": {"stamp": NUMBER, "node": {"type": "string"}, "new": PARAMETER_LIST,
                   "changed": PARAMETER_LIST, "deleted": PARAMETER_LIST},
    "required": ["stamp", "node", "new", "changed", "deleted"],
}


def parameter_value(value) -> object:
    """rcl_interfaces/ParameterValue as a JSON value (None when not set; a NaN as a string)."""
    field = PARAMETER_VALUE_FIELDS.get(value.type)
    if field is None:
        return None
    raw = getattr(value, field)
    if field == "byte_array_value":
        return [int.from_bytes(b, "little") if isinstance(b, bytes) else int(b) for b in raw]
    if isinstance(raw, (str, bool, int)):
        return raw
    if isinstance(raw, float):
        return raw if np.isfinite(raw) else str(raw)
    return [v if not isinstance(v, float) or np.isfinite(v) else str(v) for v in list(raw)]


def encode_parameter_event(msg) -> dict:
    """rcl_interfaces/ParameterEvent -> ``stamp``, ``node``, and the ``new``, ``changed`` and
    ``deleted`` parameters as ``{"name", "value"}``."""
    def params(items):
        return [{"name": p.name, "value": parameter_value(p.value)} for p in items]

    return {"stamp": stamp_seconds(msg.stamp), "node": msg.node,
            "new": params(msg.new_parameters), "changed": params(msg.changed_parameters),
            "deleted": params(msg.deleted_parameters)}


RELAYED = {
    topics.JOINT_STATES: Relayed(topics.JOINT_STATES, "sensor_msgs/msg/JointState",
                                 JOINT_STATE_SCHEMA, encode_joint_state),
    topics.OBSERVER_JOINT_STATES: Relayed(topics.OBSERVER_JOINT_STATES,
                                          "sensor_msgs/msg/JointState", JOINT_STATE_SCHEMA,
                                          encode_joint_state),
    topics.REFERENCE: Relayed(topics.REFERENCE, "adaptive_control_ros/Reference",
                              layout_schema("reference layout", REFERENCE_FIELDS),
                              layout_encoder(REFERENCE_FIELDS)),
    topics.CONTROLLER_STATE: Relayed(topics.CONTROLLER_STATE,
                                     "adaptive_control_ros/ControllerState",
                                     layout_schema("controller-state layout",
                                                   CONTROLLER_STATE_FIELDS),
                                     layout_encoder(CONTROLLER_STATE_FIELDS)),
    topics.PLANT_STATUS: Relayed(topics.PLANT_STATUS, "adaptive_control_ros/PlantStatus",
                                 layout_schema("plant-status layout", PLANT_STATUS_FIELDS),
                                 layout_encoder(PLANT_STATUS_FIELDS)),
    topics.PARAMETER_EVENTS: Relayed(topics.PARAMETER_EVENTS, "rcl_interfaces/msg/ParameterEvent",
                                     PARAMETER_EVENT_SCHEMA, encode_parameter_event),
}
"""Every topic live_view can relay, by its default name."""


def to_json_bytes(fields: dict) -> bytes:
    """The payload of a JSON channel message (compact)."""
    return json.dumps(fields, separators=(",", ":")).encode()
