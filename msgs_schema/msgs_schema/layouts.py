"""Labelled layouts of every std_msgs/Float64MultiArray the project publishes.

A layout is a sequence of fields. Each ``MultiArrayDimension`` names one field: ``label`` is
the field name, ``size`` its number of values, ``stride`` equals ``size``; the fields follow one
another in ``data`` in the order of the dimensions, starting at ``data_offset = 0``. So a bag
read anywhere explains itself, and a reader pairs a message with the state of its ``stamp``
(sim time in seconds, the header stamp of the joint state it belongs to).

No node builds a layout by hand: they use ``Layout`` and the constructors below.
"""
from __future__ import annotations

import array
from dataclasses import dataclass
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension


class SchemaError(ValueError):
    """A message does not match the layout it should have."""


MAX_ABS_VALUE = 1e6
"""Largest magnitude accepted in any state, reference or command value (SI units): no position
(rad, m), velocity, acceleration or effort (N m, N) of the project's robots comes near it, while
a corrupt or runaway value (1e300, a wrapped integer) would ruin a law's estimate or make the
simulation diverge."""


SMALL = 64
"""Arrays up to this size are checked and encoded in plain Python: a numpy call costs about a
microsecond (more on a loaded machine) whatever its size, a Python comparison of a float a few
tens of nanoseconds, and the loop's messages hold 2 to 20 values."""


def check_values(values: np.ndarray, what: str, max_abs: float = MAX_ABS_VALUE) -> None:
    """Raise SchemaError unless every value is finite and within ``max_abs``."""
    if values.ndim == 1 and values.size <= SMALL:
        if all(-max_abs <= x <= max_abs for x in values.tolist()):  # False for NaN too
            return
    elif (np.abs(values) <= max_abs).all():
        return
    within = np.abs(values) <= max_abs
    bad = float(values[~within][0])
    raise SchemaError(f"{what} holds a non-finite value ({bad})" if not np.isfinite(bad)
                      else f"{what} holds {bad:g}, beyond +-{max_abs:g}")


@dataclass(frozen=True)
class Layout:
    """Ordered fields ``(label, size)`` of a Float64MultiArray."""

    fields: tuple[tuple[str, int], ...]

    def __post_init__(self):
        labels = [label for label, _ in self.fields]
        if len(set(labels)) != len(labels):
            raise SchemaError(f"duplicate field labels in {labels}")
        for label, size in self.fields:
            if size < 0:
                raise SchemaError(f"field {label!r} has negative size {size}")

    @cached_property
    def size(self) -> int:
        return sum(size for _, size in self.fields)

    def slices(self) -> dict[str, slice]:
        return dict(self._slices)

    @cached_property
    def _slices(self) -> dict[str, slice]:
        out, start = {}, 0
        for label, size in self.fields:
            out[label] = slice(start, start + size)
            start += size
        return out

    def message(self) -> Float64MultiArray:
        """An empty message carrying this layout, to be filled by ``Encoder``."""
        msg = Float64MultiArray()
        msg.layout.dim = [
            MultiArrayDimension(label=label, size=size, stride=size) for label, size in self.fields
        ]
        msg.layout.data_offset = 0
        return msg

    def encode(self, values: Mapping[str, object]) -> Float64MultiArray:
        """A message with every field of the layout taken from ``values`` (sizes checked)."""
        return Encoder(self).encode(values)

    def decode(self, msg: Float64MultiArray, max_abs: float = np.inf) -> dict[str, np.ndarray]:
        """Fields of ``msg`` as arrays; raises SchemaError when labels or sizes are wrong or a
        value is not finite or beyond ``max_abs`` (a loop input: ``MAX_ABS_VALUE``)."""
        dims = msg.layout.dim
        got = tuple((d.label, int(d.size)) for d in dims)
        if got != self.fields:
            raise SchemaError(f"layout {got} differs from the expected {self.fields}")
        if msg.layout.data_offset != 0:
            raise SchemaError(f"data_offset {msg.layout.data_offset} is not 0")
        data = np.asarray(msg.data, dtype=float)
        if data.size != self.size:
            raise SchemaError(f"{data.size} values where the layout has {self.size}")
        check_values(data, "the message", max_abs)
        return {label: data[sl] for label, sl in self._slices.items()}

    @staticmethod
    def of(msg: Float64MultiArray) -> "Layout":
        """The layout a message declares (for readers that do not know it in advance)."""
        return Layout(tuple((d.label, int(d.size)) for d in msg.layout.dim))


class Encoder:
    """Fills one pre-built message of a layout; ``encode`` reuses it. A field's value is a
    number or anything numpy reads as an array of the field's size (in C order)."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self._fields = layout.fields
        self._msg = layout.message()

    def encode(self, values: Mapping[str, object]) -> Float64MultiArray:
        data = array.array("d")
        for label, size in self._fields:
            try:
                value = values[label]
            except KeyError:
                raise SchemaError(f"missing field {label!r}") from None
            if isinstance(value, float):  # np.float64 too
                items = (value,)
            elif isinstance(value, np.ndarray) and value.ndim == 1 and value.dtype == np.float64:
                items = value.tolist()
            else:
                items = np.asarray(value, dtype=float).reshape(-1).tolist()
            if len(items) != size:
                raise SchemaError(f"field {label!r} has {len(items)} values, layout says {size}")
            data.extend(items)
        self._msg.data = data
        return self._msg


def reference_layout(n_joints: int) -> Layout:
    """/reference: ``stamp``, ``position``, ``velocity``, ``acceleration`` (q_d, q_d', q_d'')."""
    return Layout(
        (("stamp", 1), ("position", n_joints), ("velocity", n_joints), ("acceleration", n_joints))
    )


CONTROLLER_STATE_FIELDS: Sequence[str] = (
    "stamp",
    "position_error",
    "velocity_error",
    "sliding_variable",
    "effort",
    "parameter_estimate",
    "gain",
    "gain_matrix_norm",
    "prediction_error",
)
"""Field order of /controller/state; a law without a quantity gives the field size 0."""


def controller_state_layout(
    n_joints: int, n_parameters: int = 0, n_gains: int = 0, with_estimator: bool = False
) -> Layout:
    """/controller/state: errors q - q_d and q' - q_d', the law's s, the effort sent, and where
    the law has them the parameter estimate a^, tuned gains, ||P|| and the prediction error."""
    sizes = {
        "stamp": 1,
        "position_error": n_joints,
        "velocity_error": n_joints,
        "sliding_variable": n_joints,
        "effort": n_joints,
        "parameter_estimate": n_parameters,
        "gain": n_gains,
        "gain_matrix_norm": 1 if with_estimator else 0,
        "prediction_error": n_joints if with_estimator else 0,
    }
    return Layout(tuple((label, sizes[label]) for label in CONTROLLER_STATE_FIELDS))


def decode_effort_command(msg: Float64MultiArray, n_actuators: int) -> np.ndarray:
    """Effort command of JointGroupEffortController: exactly ``n_actuators`` values, each finite
    and within ``MAX_ABS_VALUE``."""
    data = np.asarray(msg.data, dtype=float)
    if data.size != n_actuators:
        raise SchemaError(f"effort command has {data.size} values, expected {n_actuators}")
    check_values(data, "effort command")
    return data


PLANT_STATUS_LAYOUT = Layout(
    (
        ("stamp", 1),
        ("steps", 1),
        ("dropped_commands", 1),
        ("clipped_commands", 1),
        ("watchdog_timeouts", 1),
        ("watchdog_active", 1),
        ("reannounced", 1),
        ("divergences", 1),
        ("paused", 1),
    )
)
"""/plant/status: counters of the plant node since start (published once per wall second, and at
once on a pause); ``divergences``: steps on which MuJoCo's integration diverged (the step was
redone with zero effort from the last good state); ``paused``: 1 while a lockstep plant holds at
its ``pause_at`` sim time (``stamp``), waiting for ``/plant/resume``."""


def stamp_seconds(stamp) -> float:
    """A builtin_interfaces/Time as the float seconds the layouts' ``stamp`` field carries.

    Every node converts stamps with this one function (or ``lockstep.ns_seconds``, the same
    arithmetic on integer nanoseconds), so a stamp read from a JointState and the same stamp
    read back from a layout compare equal."""
    return stamp.sec + stamp.nanosec * 1e-9

