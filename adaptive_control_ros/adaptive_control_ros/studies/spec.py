"""A study spec (YAML): parsed and checked completely before anything runs.

```yaml
name: tune_tr_composite            # optional (default: the file's stem)
plant:     {file: plant_sim_ros/config/tr_robot.yaml, set: {joint_damping: [0.0, 100.0]}}
reference: {file: trajectory_ros/config/tr_circle.yaml}
law:       {file: adaptive_control_ros/config/tr_composite.yaml, set: {kd: [50.0, 50.0]}}
duration: 6.0                      # sim seconds per trial
period: 0.001                      # optional: the plant's and the law's control_period
metric:
  window: [2.0, 6.0]               # [t0, T] of the RMS / max metrics (T default: duration)
  weights: {rms_position_error: 1.0, max_position_error: 0.0, rms_effort: 0.0, settling_time: 0.0}
  settling_threshold: 0.001        # |e_j| (m or rad) of the settling time
  diverged_above: 1.0              # a run whose |e_j| exceeds this is recorded as failed
tune:                              # or sweep (exactly one)
  trials: 40
  seed: 1
  space:                           # law gains: shared (one value for every element) or per joint
    kd:  {low: 10.0, high: 1000.0, log: true}
    lam: {low: 1.0, high: 100.0, log: true, per_joint: true}
  compare:                         # optional: other laws run once each on the same case
    - {name: autotuning, file: adaptive_control_ros/config/arm3_autotuning_pid.yaml}
sweep:
  laws:                            # each with the params of its controller_node
    - {name: direct, file: adaptive_control_ros/config/tr_direct.yaml}
  grid:                            # plant_node parameters; NAME[i] is element i of an array
    "joint_damping[1]": [0.0, 50.0, 100.0]   # viscous b on phi (N m s/rad)
    "joint_friction[1]": [0.0, 2.0]          # dry friction on phi (N m)
  random:                          # optional: samples drawn uniformly (log: log-uniformly)
    samples: 4
    seed: 2
    ranges: {"position_noise_std[0]": {low: 0.0, high: 1.0e-4}}
```

``plant``, ``reference`` and ``law`` are the parameters of plant_node, trajectory_node and
controller_node: a parameter ``file`` (``ros__parameters`` of the node or of ``/**``) and/or
``set`` values over it; a relative path is looked up beside the spec, then in the repository.
Any plant_node parameter can be swept: payload mass (``mass_schedule[0]`` with
``mass_schedule_body``), damping (``joint_damping``), dry friction (``joint_friction``), spring
stiffness (``spring_stiffness``), the noise (``position_noise_std``, ``seed``), the initial
state (``initial_position``, ``initial_velocity``).
An unknown key, a bad range, an unknown law or parameter raises ``SpecError`` naming it.
"""
from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import yaml

from ..build import (LAWS, GainsRefused, build_law, build_plant, build_reference, gain_fields,
                     law_gain_values, ros_parameters)

REPOSITORY = Path(__file__).resolve().parents[3]
"""The source tree (for spec paths relative to it)."""
METRICS = ("rms_position_error", "max_position_error", "rms_effort", "settling_time")
INDEXED = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


class SpecError(ValueError):
    """A spec that cannot run; the message names the key."""


@dataclass(frozen=True)
class Dimension:
    """One searched or swept value: parameter ``name``, element ``index`` (None: the whole
    value, broadcast over an array parameter)."""

    key: str  # as written: "kd", "kd[0]", "joint_damping[1]"
    name: str
    index: Optional[int]
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    integer: bool = False
    values: tuple = ()


@dataclass
class Metric:
    window: tuple[float, float]
    weights: dict[str, float]
    settling_threshold: float = 1e-3
    diverged_above: float = 1.0


@dataclass
class Spec:
    name: str
    path: Optional[Path]
    plant: dict
    reference: dict
    law: dict  # tune: the baseline law; sweep: unused
    duration: float
    metric: Metric
    kind: str  # "tune" or "sweep"
    trials: int = 0
    seed: int = 0
    space: list[Dimension] = field(default_factory=list)
    laws: list[tuple[str, dict]] = field(default_factory=list)
    compare: list[tuple[str, dict]] = field(default_factory=list)
    grid: list[Dimension] = field(default_factory=list)
    samples: int = 0
    sample_seed: int = 0
    ranges: list[Dimension] = field(default_factory=list)
    text: str = ""


def _keys(where: str, mapping: Any, allowed: tuple, required: tuple = ()) -> dict:
    if not isinstance(mapping, dict):
        raise SpecError(f"{where}: expected a mapping, got {mapping!r}")
    unknown = sorted(set(mapping) - set(allowed))
    if unknown:
        raise SpecError(f"{where}: unknown key {', '.join(map(str, unknown))} "
                        f"(allowed: {', '.join(allowed)})")
    missing = [k for k in required if k not in mapping]
    if missing:
        raise SpecError(f"{where}: missing key {', '.join(missing)}")
    return mapping


def _number(where: str, value: Any, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{where}: expected a number, got {value!r}")
    if positive and not value > 0:
        raise SpecError(f"{where}: must be > 0, got {value}")
    return float(value)


def _integer(where: str, value: Any, low: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise SpecError(f"{where}: expected an integer >= {low}, got {value!r}")
    return value


def _find(path: str, base: Optional[Path], where: str) -> Path:
    p = Path(path)
    for candidate in ([p] if p.is_absolute() else [(base or Path.cwd()) / p, REPOSITORY / p]):
        if candidate.is_file():
            return candidate.resolve()
    raise SpecError(f"{where}.file: no such file {path}")


def _node_parameters(where: str, entry: Any, node: str, base: Optional[Path]) -> dict:
    entry = _keys(where, entry, ("file", "set", "name") if where.endswith("]")
                  else ("file", "set"))
    values: dict = {}
    if "file" in entry:
        path = _find(str(entry["file"]), base, where)
        try:
            values.update(ros_parameters(path, node))
        except (ValueError, yaml.YAMLError) as err:
            raise SpecError(f"{where}.file: {err}") from None
    if "set" in entry:
        if not isinstance(entry["set"], dict):
            raise SpecError(f"{where}.set: expected a mapping of parameter values")
        values.update(entry["set"])
    values.pop("use_sim_time", None)
    return values


def apply_value(params: dict, dim: Dimension, value, where: str = "") -> None:
    """Set ``dim`` to ``value`` in node parameters ``params`` (in place)."""
    if dim.index is None:
        current = params.get(dim.name)
        params[dim.name] = ([value] * len(current) if isinstance(current, list) else value)
        return
    current = params.get(dim.name)
    if not isinstance(current, list) or dim.index >= len(current):
        raise SpecError(f"{where or dim.key}: {dim.name} must be given as an array of more than "
                        f"{dim.index} values (in the params file or set) to vary {dim.key}")
    params[dim.name] = [float(v) for v in current]
    params[dim.name][dim.index] = value


def _dimension(where: str, key: str, entry: Any, grid: bool = False) -> Dimension:
    match = INDEXED.match(str(key))
    if not match:
        raise SpecError(f"{where}: bad parameter name {key!r} (NAME or NAME[i])")
    name, index = match.group(1), None if match.group(2) is None else int(match.group(2))
    if grid:
        if not isinstance(entry, list) or not entry:
            raise SpecError(f"{where}.{key}: expected a non-empty list of values")
        values = tuple(_number(f"{where}.{key}", v) if not isinstance(v, int) or isinstance(v, bool)
                       else v for v in entry)
        return Dimension(str(key), name, index, values=values)
    entry = _keys(f"{where}.{key}", entry, ("low", "high", "log", "per_joint", "integer"),
                  ("low", "high"))
    low, high = _number(f"{where}.{key}.low", entry["low"]), _number(f"{where}.{key}.high", entry["high"])
    log = bool(entry.get("log", False))
    if not low < high:
        raise SpecError(f"{where}.{key}: bad range: low {low} must be below high {high}")
    if log and low <= 0:
        raise SpecError(f"{where}.{key}: bad range: log scale needs low > 0, got {low}")
    return Dimension(str(key), name, index, low, high, log, bool(entry.get("integer", False)))


def _tune_space(where: str, entries: Any, law: dict) -> list[Dimension]:
    entries = _keys(where, entries, tuple(map(str, entries or {})))
    if not entries:
        raise SpecError(f"{where}: empty search space")
    try:
        law_type, gains_type, robot, gains = law_gain_values(law)
    except (ValueError, FileNotFoundError) as err:
        raise SpecError(f"law: {err}") from None
    fields_ = {f.name: f for f in gain_fields(gains_type, robot.n)}
    dims = []
    for key, entry in entries.items():
        per_joint = isinstance(entry, dict) and entry.get("per_joint", False)
        dim = _dimension(where, key, entry)
        f = fields_.get(dim.name)
        if f is None:
            raise SpecError(f"{where}.{key}: {law['controller']} has no gain {dim.name} "
                            f"(its gains: {', '.join(fields_)})")
        if f.kind not in ("double", "double_array"):
            raise SpecError(f"{where}.{key}: {dim.name} is a {f.kind}, not a number to tune")
        if (f.low is not None and dim.low < f.low) or (f.high is not None and dim.high > f.high):
            raise SpecError(f"{where}.{key}: bad range [{dim.low}, {dim.high}]: {dim.name} "
                            f"accepts [{f.low}, {f.high}]")
        if per_joint:
            if f.kind != "double_array" or dim.index is not None:
                raise SpecError(f"{where}.{key}: per_joint needs an array gain without [i]")
            length = len(gains[dim.name])
            dims += [Dimension(f"{dim.name}[{i}]", dim.name, i, dim.low, dim.high, dim.log)
                     for i in range(length)]
        else:
            dims.append(dim)
    law.update({d.name: gains[d.name] for d in dims})  # arrays present for the indexed ones
    return dims


def load_spec(path: Path | str, trials: Optional[int] = None) -> Spec:
    """The spec of a YAML file; ``trials`` overrides tune.trials."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise SpecError(f"{path}: {err}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise SpecError(f"{path}: not YAML: {err}") from None
    return parse_spec(data, path.stem, path.parent.resolve(), text, trials, path.resolve())


def parse_spec(data: Any, default_name: str = "study", base: Optional[Path] = None,
               text: str = "", trials: Optional[int] = None, path: Optional[Path] = None) -> Spec:
    """Check everything a run needs: keys, ranges, the law and its parameters, the plant and
    reference parameters (each built once), the baseline gains."""
    data = _keys("spec", data, ("name", "plant", "reference", "law", "duration", "period",
                                "metric", "tune", "sweep"), ("plant", "reference", "duration"))
    kinds = [k for k in ("tune", "sweep") if k in data]
    if len(kinds) != 1:
        raise SpecError("spec: give exactly one of tune or sweep")
    kind = kinds[0]
    duration = _number("duration", data["duration"], positive=True)
    plant = _node_parameters("plant", data["plant"], "plant", base)
    reference = _node_parameters("reference", data["reference"], "trajectory", base)
    law = _node_parameters("law", data["law"], "controller", base) if "law" in data else {}
    if "period" in data:
        period = _number("period", data["period"], positive=True)
        plant["control_period"] = period
        law["control_period"] = period
    m = _keys("metric", data.get("metric", {}), ("window", "weights", "settling_threshold",
                                                "diverged_above"))
    window = m.get("window", [0.0, duration])
    if not isinstance(window, list) or len(window) != 2:
        raise SpecError(f"metric.window: expected [t0, T], got {window!r}")
    t0 = _number("metric.window[0]", window[0])
    t1 = duration if window[1] is None else _number("metric.window[1]", window[1])
    if not 0 <= t0 < t1 <= duration:
        raise SpecError(f"metric.window: bad range [{t0}, {t1}]: needs 0 <= t0 < T <= duration {duration}")
    weights = _keys("metric.weights", m.get("weights", {"rms_position_error": 1.0}), METRICS)
    weights = {k: _number(f"metric.weights.{k}", v) for k, v in weights.items()}
    if not any(weights.values()):
        raise SpecError("metric.weights: at least one weight must be non-zero")
    metric = Metric((t0, t1), weights,
                    _number("metric.settling_threshold", m.get("settling_threshold", 1e-3), True),
                    _number("metric.diverged_above", m.get("diverged_above", 1.0), True))
    spec = Spec(str(data.get("name", default_name)), path, plant, reference, law, duration,
                metric, kind, text=text)
    if kind == "tune":
        if not law:
            raise SpecError("law: a tune needs the law and its baseline gains")
        t = _keys("tune", data["tune"], ("trials", "seed", "space", "compare"), ("space",))
        spec.trials = trials if trials is not None else _integer("tune.trials", t.get("trials", 20), 1)
        spec.seed = _integer("tune.seed", t.get("seed", 0))
        _check_law("law", law)
        spec.space = _tune_space("tune.space", t["space"], law)
        spec.compare = _laws("tune.compare", t.get("compare", []), {}, data, plant, base)
    else:
        s = _keys("sweep", data["sweep"], ("laws", "grid", "random"), ("laws",))
        if not s["laws"]:
            raise SpecError("sweep.laws: expected a non-empty list of laws")
        spec.laws = _laws("sweep.laws", s["laws"], law, data, plant, base)
        grid = _keys("sweep.grid", s.get("grid", {}), tuple(map(str, s.get("grid") or {})))
        spec.grid = [_dimension("sweep.grid", k, v, grid=True) for k, v in grid.items()]
        if "random" in s:
            r = _keys("sweep.random", s["random"], ("samples", "seed", "ranges"),
                      ("samples", "ranges"))
            spec.samples = _integer("sweep.random.samples", r["samples"], 1)
            spec.sample_seed = _integer("sweep.random.seed", r.get("seed", 0))
            ranges = _keys("sweep.random.ranges", r["ranges"], tuple(map(str, r["ranges"] or {})))
            spec.ranges = [_dimension("sweep.random.ranges", k, v) for k, v in ranges.items()]
        if not spec.grid and not spec.ranges:
            raise SpecError("sweep: give a grid and/or random samples")
        for dim in spec.grid + spec.ranges:
            probe = copy.deepcopy(plant)
            apply_value(probe, dim, dim.values[0] if dim.values else dim.low,
                        f"sweep {dim.key}")
            _check_plant(f"sweep {dim.key}", probe)
    _check_plant("plant", plant)
    try:
        build_reference(reference)
    except (ValueError, FileNotFoundError) as err:
        raise SpecError(f"reference: {err}") from None
    return spec


def _laws(where: str, entries: Any, defaults: dict, data: dict, plant: dict,
          base: Optional[Path]) -> list[tuple[str, dict]]:
    """[(label, controller_node parameters)] of a list of law entries (file, set, name)."""
    if not isinstance(entries, list):
        raise SpecError(f"{where}: expected a list of laws")
    laws = []
    for i, entry in enumerate(entries):
        values = {**defaults, **_node_parameters(f"{where}[{i}]", entry, "controller", base)}
        if "period" in data:
            values["control_period"] = plant["control_period"]
        label = str(entry.get("name", values.get("controller", f"law{i}")))
        _check_law(f"{where}[{i}] ({label})", values)
        laws.append((label, values))
    labels = [label for label, _ in laws]
    if len(set(labels)) != len(labels):
        raise SpecError(f"{where}: names must differ, got {labels}")
    return laws


def _check_law(where: str, values: dict) -> None:
    if values.get("controller", "composite") not in LAWS:
        raise SpecError(f"{where}: unknown law {values.get('controller')!r} "
                        f"(one of {', '.join(LAWS)})")
    try:
        build_law(values)
    except GainsRefused as err:
        raise SpecError(f"{where}: gains refused: {err}") from None
    except (ValueError, FileNotFoundError, TypeError) as err:
        raise SpecError(f"{where}: {err}") from None


def _check_plant(where: str, values: dict) -> None:
    try:
        build_plant(values)
    except (ValueError, FileNotFoundError, TypeError) as err:
        raise SpecError(f"{where}: {err}") from None

