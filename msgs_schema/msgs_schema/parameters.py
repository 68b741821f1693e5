"""Declared, validated node parameters (Jazzy's three-stage parameter API).

Each node lists its parameters as ``ParameterSpec``s. ``ParameterSet``:
- declares them with a descriptor (description, range, read-only);
- accepts integers where a double is declared (``-p kd:=50``), at start-up and at run time
  (a pre-set callback turns INTEGER into DOUBLE and INTEGER_ARRAY into DOUBLE_ARRAY);
- validates every value, the start-up ones included (the on-set callback is registered before
  the parameters are declared, so an override from the command line goes through it too), and
  refuses wrong type, length, NaN/Inf and out-of-range values with the reason, keeping the old
  value; a cross-parameter check runs on the whole candidate set;
- hands accepted values to the node in a post-set callback, to be applied at its next step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Optional

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.parameter import Parameter

from . import rclpy_compat

_TYPES = {
    "double": Parameter.Type.DOUBLE,
    "double_array": Parameter.Type.DOUBLE_ARRAY,
    "integer": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "string": Parameter.Type.STRING,
    "string_array": Parameter.Type.STRING_ARRAY,
}


@dataclass
class ParameterSpec:
    """One parameter: its type, default, meaning and what values it accepts.

    ``low``/``high`` bound a double or every element of a double array; ``length`` fixes an
    array's length (an int, or a callable returning the allowed length or None for any);
    ``choices`` restricts a string; ``check`` returns a reason string to refuse a value.
    """

    name: str
    kind: str
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    read_only: bool = False
    length: Any = None
    choices: Optional[tuple] = None
    check: Optional[Callable[[Any], Optional[str]]] = None
    allow_empty: bool = False

    def __post_init__(self):
        if self.kind not in _TYPES:
            raise ValueError(f"{self.name}: unknown kind {self.kind!r}")
        if self.kind.endswith("_array") and len(self.default) == 0:
            # rclpy infers BYTE_ARRAY from an empty list and then refuses it as the wrong type.
            raise ValueError(f"{self.name}: an array parameter needs a non-empty default")

    def descriptor(self) -> ParameterDescriptor:
        extra = []
        if self.choices:
            extra.append("one of: " + ", ".join(self.choices))
        if isinstance(self.length, int):
            extra.append(f"length {self.length}")
        text = self.description + (" (" + "; ".join(extra) + ")" if extra else "")
        d = ParameterDescriptor(
            name=self.name,
            type=_TYPES[self.kind].value,
            description=text,
            read_only=self.read_only,
        )
        if self.kind in ("double", "double_array") and self.low is not None and self.high is not None:
            # The descriptor range (step 0: continuous) is also what `ros2 param describe` shows.
            d.floating_point_range = [
                FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)
            ]
        return d

    def validate(self, value: Any) -> Optional[str]:
        """Reason for refusing ``value``, or None when it is acceptable."""
        if self.kind in ("double", "double_array"):
            values = [value] if self.kind == "double" else list(value)
            for v in values:
                if not math.isfinite(v):
                    return f"{self.name}: {v} is not finite"
                if self.low is not None and v < self.low:
                    return f"{self.name}: {v} is below the minimum {self.low}"
                if self.high is not None and v > self.high:
                    return f"{self.name}: {v} is above the maximum {self.high}"
        if self.kind == "integer":
            if self.low is not None and value < self.low:
                return f"{self.name}: {value} is below the minimum {self.low}"
            if self.high is not None and value > self.high:
                return f"{self.name}: {value} is above the maximum {self.high}"
        if self.kind.endswith("_array"):
            n = self.length() if callable(self.length) else self.length
            if n is not None and len(value) != n and not (self.allow_empty and len(value) == 0):
                return f"{self.name}: {len(value)} values given, {n} expected"
        if self.choices is not None and value not in self.choices:
            return f"{self.name}: {value!r} is not one of {', '.join(self.choices)}"
        if self.check is not None:
            return self.check(value)
        return None


def _as_python(spec: ParameterSpec, value: Any) -> Any:
    if spec.kind == "double_array":
        return [float(v) for v in value]
    if spec.kind == "string_array":
        return [str(v) for v in value]
    if spec.kind == "double":
        return float(value)
    return value


def _coerce(spec: ParameterSpec, param: Parameter) -> Parameter:
    """INTEGER -> DOUBLE and INTEGER_ARRAY -> DOUBLE_ARRAY where a double is declared."""
    if spec.kind == "double" and param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if spec.kind == "double_array" and param.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    return param


def _coerce_all(specs: Mapping[str, ParameterSpec], params: list[Parameter]) -> list[Parameter]:
    return [_coerce(specs[p.name], p) if p.name in specs else p for p in params]


@dataclass
class ParameterSet:
    """The declared parameters of one node and their current accepted values."""

    node: Any
    specs: Iterable[ParameterSpec]
    check_all: Optional[Callable[[Mapping[str, Any]], Optional[str]]] = None
    on_change: Optional[Callable[[dict], None]] = None
    values: dict = field(default_factory=dict)
    refused: int = 0

    def __post_init__(self):
        self.specs = {s.name: s for s in self.specs}
        node = self.node
        overrides = rclpy_compat.parameter_overrides(node)  # command-line values, undeclared
        for name, spec in self.specs.items():
            if name in overrides:
                overrides[name] = _coerce(spec, overrides[name])
        self._declaring = True
        # rclpy concatenates the outputs of all pre-set callbacks, so a node gets exactly one,
        # which knows the specs of every ParameterSet of the node.
        shared, new = rclpy_compat.node_state(node, "parameter_set_specs", dict)
        if new:
            node.add_pre_set_parameters_callback(lambda params: _coerce_all(shared, params))
            warning = rclpy_compat.check()
            if warning:
                node.get_logger().warning(warning)
        shared.update(self.specs)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)
        for name, spec in self.specs.items():
            value = node.declare_parameter(name, spec.default, spec.descriptor()).value
            self.values[name] = _as_python(spec, value)
        self._declaring = False
        if self.check_all is not None:
            reason = self.check_all(self.values)
            if reason:
                raise ValueError(reason)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        candidate = dict(self.values)
        for p in params:
            spec = self.specs.get(p.name)
            if spec is None:
                continue
            # rclpy has already refused a wrong type and a scalar outside the descriptor range
            value = _as_python(spec, p.value)
            reason = spec.validate(value)
            if reason:
                return self._refuse(reason)
            candidate[p.name] = value
        if self.check_all is not None and not self._declaring:
            reason = self.check_all(candidate)
            if reason:
                return self._refuse(reason)
        return SetParametersResult(successful=True, reason="")

    def _refuse(self, reason: str) -> SetParametersResult:
        self.refused += 1
        if not self._declaring:
            self.node.get_logger().warning(f"parameter refused: {reason}")
        return SetParametersResult(successful=False, reason=reason)

    def _post_set(self, params: list[Parameter]) -> None:
        changed = {}
        for p in params:
            spec = self.specs.get(p.name)
            if spec is not None:
                changed[p.name] = _as_python(spec, p.value)
        self.values.update(changed)
        if changed and self.on_change is not None and not self._declaring:
            self.on_change(changed)
