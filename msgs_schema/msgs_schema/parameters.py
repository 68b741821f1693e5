"""Declared, validated node parameters (Jazzy's three-stage parameter API).

Each node lists its parameters as ``ParameterSpec``s. ``ParameterSet``:
- declares them with a descriptor (description, range, read-only);
- accepts integers where a double is declared (``-p kd:=50``), at start-up and at run time
  (a pre-set callback turns INTEGER into DOUBLE and INTEGER_ARRAY into DOUBLE_ARRAY), and one
  number where an array of doubles is (``-p kd:=50`` is ``[50.0]``, which a per-joint gain
  takes as one for all; an array of fixed length refuses it with the length it needs);
- validates every value, the start-up ones included (the on-set callback is registered before
  the parameters are declared, so an override from the command line goes through it too), and
  refuses wrong type, length, NaN/Inf and out-of-range values with the reason, keeping the old
  value; a cross-parameter check runs on the whole candidate set;
- hands accepted values to the node in a post-set callback, to be applied at its next step.

Every refusal of a value says what the parameter accepts (``ParameterSpec.accepts``).
``check_undeclared(node, args)`` (run by ``runtime.run_nodes`` once a node is built) finds the
overrides given to a node that it does not declare, and names the closest declared names: one
meant for this node alone (``-p``, its own section of a params file) is refused (ValueError),
one in a section other nodes read too (``/**``) is returned as a warning.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Optional

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.parameter import Parameter

from . import param_sources, rclpy_compat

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

    def accepts(self) -> str:
        """What this parameter takes, with an example, for refusal messages."""
        bounds = ""
        if self.low is not None and self.high is not None:
            bounds = f" in [{self.low:g}, {self.high:g}]"
        elif self.low is not None:
            bounds = f" >= {self.low:g}"
        elif self.high is not None:
            bounds = f" <= {self.high:g}"
        n = self.length() if callable(self.length) else self.length
        if self.kind == "double":
            what, example = f"a number{bounds}", f"{self.name}:=1.5"
        elif self.kind == "integer":
            what, example = f"an integer{bounds}", f"{self.name}:=2"
        elif self.kind == "bool":
            what, example = "true or false", f"{self.name}:=true"
        elif self.kind == "string":
            what = "one of " + ", ".join(self.choices) if self.choices else "a string"
            example = f"{self.name}:={self.choices[0] if self.choices else 'text'}"
        elif self.kind == "string_array":
            what, example = "a list of strings", f'"{self.name}:=[a, b]"'
        elif n is not None:
            what = f"a list of {n} numbers{bounds}"
            example = f'"{self.name}:=[{", ".join(["1.0"] * n)}]"'
        else:
            what = f"one number (for all) or a list of numbers{bounds}"
            example = f'{self.name}:=50 or "{self.name}:=[50.0, 60.0]"'
        return f"{self.name} takes {what}, e.g. {example}"

    def validate(self, value: Any) -> Optional[str]:
        """Reason for refusing ``value`` (saying what is accepted), or None when acceptable."""
        reason = self._validate(value)
        if reason is not None:
            return f"{reason} ({self.accepts()})"
        return None if self.check is None else self.check(value)

    def _validate(self, value: Any) -> Optional[str]:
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
    """INTEGER -> DOUBLE and INTEGER_ARRAY -> DOUBLE_ARRAY where a double is declared; one
    INTEGER or DOUBLE -> a DOUBLE_ARRAY of one value where an array of doubles is."""
    if spec.kind == "double" and param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if spec.kind == "double_array" and param.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    if spec.kind == "double_array" and param.type_ in (Parameter.Type.INTEGER,
                                                       Parameter.Type.DOUBLE):
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(param.value)])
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
            try:
                value = node.declare_parameter(name, spec.default, spec.descriptor()).value
            except InvalidParameterTypeException:
                given = overrides[name]
                raise ValueError(f"{name}: {given.value!r} ({given.type_.name.lower()}) is not "
                                 f"accepted: {spec.accepts()}") from None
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


def check_undeclared(node, args: Iterable[str]) -> list[str]:
    """Overrides given to ``node`` (by ``args``, its command line) that it has not declared:
    ValueError naming the first meant for this node alone (``-p``, its own section of a params
    file), with the closest declared names; the warnings for those in a section that other
    nodes read too (``/**``). Call it once every parameter of the node is declared."""
    declared = list(node.list_parameters([], 0).names)
    given = param_sources.sources(args, node.get_fully_qualified_name())
    warnings = []
    for name in rclpy_compat.parameter_overrides(node):
        if node.has_parameter(name):
            continue
        close = difflib.get_close_matches(name, declared, n=3, cutoff=0.6)
        hint = f"; closest: {', '.join(close)}" if close else ""
        source = given.get(name, param_sources.Source("the command line", True))
        text = (f"{name} (from {source.where}) is not a parameter of "
                f"{node.get_fully_qualified_name()}{hint}")
        if source.own:
            raise ValueError(f"{text} (`param.sh list {node.get_fully_qualified_name()}` lists "
                             "them all)")
        warnings.append(f"{text}: ignored here, another node reading the section may take it")
    return warnings
