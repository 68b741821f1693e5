"""Text of the project's messages with their fields by name, and a topic's rate (no rclpy).

``format_message``: a labelled Float64MultiArray (msgs_schema.layouts) prints one line per
field, ``label: [values]``; one without layout (an effort command) prints ``data``; any other
message prints its fields as the message class declares them (nested ones indented).
``RateMeter``: the rate of a topic from the receive times of its last ``window`` messages,
rate = (n - 1) / (t_last - t_first), with the min, max and standard deviation of the gaps
(what ``ros2 topic hz`` prints).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Optional

import numpy as np
from std_msgs.msg import Float64MultiArray

from msgs_schema.layouts import Layout


def _value_text(value) -> str:
    if isinstance(value, (np.ndarray, list, tuple)) or hasattr(value, "tolist"):
        values = np.asarray(value).tolist()
        return "[" + ", ".join(f"{v:.9g}" if isinstance(v, float) else repr(v) for v in values) + "]"
    if isinstance(value, float):
        return f"{value:.9g}"
    return repr(value) if isinstance(value, str) else str(value)


def message_fields(msg) -> dict[str, object]:
    """Field name -> value of a message: a labelled layout's fields, else the message's own."""
    if isinstance(msg, Float64MultiArray):
        layout = Layout.of(msg)
        if not layout.fields:
            return {"data": np.asarray(msg.data, dtype=float)}
        return layout.decode(msg)
    return {name: getattr(msg, name) for name in msg.get_fields_and_field_types()}


def _lines(fields: dict[str, object], indent: str) -> list[str]:
    out = []
    for name, value in fields.items():
        if hasattr(value, "get_fields_and_field_types"):
            out.append(f"{indent}{name}:")
            out.extend(_lines(message_fields(value), indent + "  "))
        elif isinstance(value, list) and value and hasattr(value[0], "get_fields_and_field_types"):
            out.append(f"{indent}{name}:")
            for item in value:
                sub = _lines(message_fields(item), indent + "    ")
                out.append(indent + "  - " + sub[0].lstrip())
                out.extend(sub[1:])
        else:
            out.append(f"{indent}{name}: {_value_text(value)}")
    return out


def format_message(msg, field: Optional[str] = None) -> str:
    """The message as ``name: value`` lines; ``field``: only that field (dotted for nested
    fields, e.g. ``header.stamp``), raising KeyError naming the fields there are."""
    fields = message_fields(msg)
    if field is None:
        return "\n".join(_lines(fields, ""))
    value: object = msg
    for part in field.split("."):
        fields = message_fields(value)
        if part not in fields:
            raise KeyError(f"no field {part!r} (fields: {', '.join(fields)})")
        value = fields[part]
    if hasattr(value, "get_fields_and_field_types"):
        return "\n".join(_lines(message_fields(value), ""))
    return _value_text(value)


@dataclass(frozen=True)
class Rate:
    """Rate statistics over ``count`` messages received between first_ns and last_ns."""

    rate: float
    min_gap: float
    max_gap: float
    std_gap: float
    count: int
    first_ns: int
    last_ns: int

    def text(self) -> str:
        return (f"average rate: {self.rate:.3f} Hz\n\tmin: {self.min_gap:.6f}s max: "
                f"{self.max_gap:.6f}s std dev: {self.std_gap:.6f}s window: {self.count}\n"
                f"\treceived: {self.first_ns} .. {self.last_ns} ns")


class RateMeter:
    """Receive times (ns) of the last ``window`` messages of a topic."""

    def __init__(self, window: int = 10000):
        if window < 2:
            raise ValueError(f"window must be at least 2 messages, got {window}")
        self.times: deque[int] = deque(maxlen=window)
        self.total = 0

    def add(self, receive_ns: int) -> None:
        self.times.append(int(receive_ns))
        self.total += 1

    def rate(self) -> Optional[Rate]:
        """None until two messages have come."""
        if len(self.times) < 2:
            return None
        t = np.array(self.times, dtype=np.int64)
        gaps = np.diff(t) * 1e-9
        span = (t[-1] - t[0]) * 1e-9
        rate = (len(t) - 1) / span if span > 0 else float("inf")
        return Rate(rate, float(gaps.min()), float(gaps.max()), float(gaps.std()), len(t),
                    int(t[0]), int(t[-1]))
