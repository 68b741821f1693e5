"""A study spec (YAML), parsed and checked completely before anything runs, and resolved once
into the plan the engine runs: candidates (laws, or a tune's trials) x ``conditions``.
docs/studies.md describes every key with an example of each kind; in short:

```yaml
name: tune_tr_composite            # optional (default: the file's stem)
plant:     {file: plant_sim_ros/config/tr_robot.yaml, set: {joint_damping: [0.0, 0.0]}}
reference: {file: trajectory_ros/config/tr_circle.yaml}
law:       {file: adaptive_control_ros/config/tr_composite.yaml, set: {kd: [50.0, 50.0]}}
duration: 6.0                      # sim seconds per case
period: 0.001                      # optional: the plant's and the law's control_period
metric: {window: [2.0, 6.0], weights: {rms_position_error: 1.0}, settling_threshold: 0.001,
         diverged_above: 1.0}
tune:                              # or sweep (exactly one)
  trials: 40
  seed: 1
  space: {kd: {low: 10.0, high: 1000.0, log: true}, lam: {low: 1.0, high: 100.0, per_joint: true}}
  compare: [{name: autotuning, file: adaptive_control_ros/config/arm3_autotuning_pid.yaml}]
  conditions:                      # optional: a robust tune, every trial run at each condition
    grid: {"joint_damping[1]": [0.0, 50.0]}
    random: {samples: 4, seed: 2, ranges: {"mass_schedule[0]": {low: 1.0, high: 3.0}}}
  reduce: worst                    # worst (default), mean or {quantile: 0.9}
  objectives: [rms_position_error, rms_effort]   # optional: multi-objective (Pareto front)
  choose: {least: rms_effort, within: {rms_position_error: 0.1}}   # the pick on the front
  sampler: tpe                     # tpe (default) or nsga2 (with population: N)
sweep:
  laws: [{name: direct, file: adaptive_control_ros/config/tr_direct.yaml}]
  grid: {"joint_damping[1]": [0.0, 50.0, 100.0], kd: [50.0, 100.0]}
  random: {samples: 4, seed: 2, ranges: {"position_noise_std[0]": {low: 0.0, high: 1.0e-4}}}
```

``plant``, ``reference`` and ``law`` are the parameters of plant_node, trajectory_node and
controller_node: a parameter ``file`` (``ros__parameters`` of the node or of ``/**``) and/or
``set`` values over it; a relative path is looked up beside the spec, then in the repository.
A condition (``grid``, ``random``) names any plant_node parameter (payload mass
``mass_schedule[0]`` with ``mass_schedule_body``, ``joint_damping``, ``joint_friction``,
``spring_stiffness``, ``position_noise_std``, ``seed``, ``initial_position`` ...) or any
controller_node parameter (a gain such as ``kd``, the model's initial estimate ``a0``);
``plant.NAME`` or ``law.NAME`` where both nodes have it. NAME[i] is element i of an array; NAME
alone sets every element. An unknown key, a bad range, an unknown law or parameter raises
``SpecError`` naming it.
"""
from __future__ import annotations

import copy
import itertools
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

from ..build import (LAW_STRUCTURE, LAWS, GainsRefused, build_law, build_plant,
                     build_reference, gain_fields, law_gain_values, ros_parameters)

REPOSITORY = Path(__file__).resolve().parents[3]
"""The source tree (for spec paths relative to it)."""
METRICS = ("rms_position_error", "max_position_error", "rms_effort", "rms_effort_rate",
           "settling_time")
INDEXED = re.compile(r"^(?:(plant|law)\.)?([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")
REDUCTIONS = ("worst", "mean")


class SpecError(ValueError):
    """A spec that cannot run; the message names the key."""


@dataclass(frozen=True)
class Dimension:
    """One searched or varied value: parameter ``name`` of node ``node`` ("plant" or "law"),
    element ``index`` (None: the whole value, broadcast over an array parameter)."""

    key: str  # as written: "kd", "kd[0]", "joint_damping[1]", "law.control_period"
    name: str
    index: Optional[int]
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    integer: bool = False
    values: tuple = ()
    node: str = "law"


@dataclass
class Metric:
    window: tuple[float, float]
    weights: dict[str, float]
    settling_threshold: float = 1e-3
    diverged_above: float = 1.0


@dataclass(frozen=True)
class Objectives:
    """What a tune minimises: ``names`` (metric names, or "objective" for the weighted sum),
    each reduced over the conditions by ``reduce`` ("worst", "mean" or a quantile q in (0, 1));
    with two or more, the pick on the Pareto front: the least ``least`` among the front's
    trials within ``within`` = {name: fraction} of the front's best of that name."""

    names: tuple = ("objective",)
    reduce: Any = "worst"
    least: str = ""
    within: tuple = ()  # ((name, fraction), ...)
    sampler: str = "tpe"
    population: int = 0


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
    conditions: list[dict] = field(default_factory=lambda: [{}])
    dimensions: dict[str, Dimension] = field(default_factory=dict)  # the conditions' by key
    robust: bool = False  # a tune with conditions
    objectives: Objectives = field(default_factory=Objectives)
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
    node, name = match.group(1) or "", match.group(2)
    index = None if match.group(3) is None else int(match.group(3))
    if grid:
        if not isinstance(entry, list) or not entry:
            raise SpecError(f"{where}.{key}: expected a non-empty list of values")
        values = tuple(_number(f"{where}.{key}", v) if not isinstance(v, int) or isinstance(v, bool)
                       else v for v in entry)
        return Dimension(str(key), name, index, values=values, node=node)
    entry = _keys(f"{where}.{key}", entry, ("low", "high", "log", "per_joint", "integer"),
                  ("low", "high"))
    low, high = _number(f"{where}.{key}.low", entry["low"]), _number(f"{where}.{key}.high", entry["high"])
    log = bool(entry.get("log", False))
    if not low < high:
        raise SpecError(f"{where}.{key}: bad range: low {low} must be below high {high}")
    if log and low <= 0:
        raise SpecError(f"{where}.{key}: bad range: log scale needs low > 0, got {low}")
    return Dimension(str(key), name, index, low, high, log, bool(entry.get("integer", False)),
                     node=node)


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
        if dim.node == "plant":
            raise SpecError(f"{where}.{key}: the search space holds law gains, not plant parameters")
        dim = replace(dim, node="law")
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
        t = _keys("tune", data["tune"], ("trials", "seed", "space", "compare", "conditions",
                                         "reduce", "objectives", "choose", "sampler",
                                         "population"), ("space",))
        spec.trials = trials if trials is not None else _integer("tune.trials", t.get("trials", 20), 1)
        spec.seed = _integer("tune.seed", t.get("seed", 0))
        _check_law("law", law)
        spec.space = _tune_space("tune.space", t["space"], law)
        spec.compare = _laws("tune.compare", t.get("compare", []), {}, data, plant, base)
        spec.objectives = _objectives(t)
        if "conditions" in t:
            c = _keys("tune.conditions", t["conditions"], ("grid", "random"))
            _conditions(spec, "tune.conditions", c, [law] + [v for _, v in spec.compare])
    else:
        s = _keys("sweep", data["sweep"], ("laws", "grid", "random"), ("laws",))
        if not s["laws"]:
            raise SpecError("sweep.laws: expected a non-empty list of laws")
        spec.laws = _laws("sweep.laws", s["laws"], law, data, plant, base)
        _conditions(spec, "sweep", s, [v for _, v in spec.laws])
    _check_plant("plant", plant)
    try:
        build_reference(reference)
    except (ValueError, FileNotFoundError) as err:
        raise SpecError(f"reference: {err}") from None
    return spec


def _conditions(spec: Spec, where: str, entry: dict, laws: list[dict]) -> None:
    """The grid and random dimensions of ``entry`` into ``spec``, each checked on the plant or
    on every law (their arrays filled in where an element is varied), and ``spec.conditions``:
    the grid's product (the first key slowest) times the random samples."""
    grid = _keys(f"{where}.grid", entry.get("grid", {}), tuple(map(str, entry.get("grid") or {})))
    spec.grid = [_dimension(f"{where}.grid", k, v, grid=True) for k, v in grid.items()]
    if "random" in entry:
        r = _keys(f"{where}.random", entry["random"], ("samples", "seed", "ranges"),
                  ("samples", "ranges"))
        spec.samples = _integer(f"{where}.random.samples", r["samples"], 1)
        spec.sample_seed = _integer(f"{where}.random.seed", r.get("seed", 0))
        ranges = _keys(f"{where}.random.ranges", r["ranges"], tuple(map(str, r["ranges"] or {})))
        spec.ranges = [_dimension(f"{where}.random.ranges", k, v) for k, v in ranges.items()]
    if not spec.grid and not spec.ranges:
        raise SpecError(f"{where}: give a grid and/or random samples")
    spec.grid = [_placed(f"{where} {d.key}", d, spec.plant, laws) for d in spec.grid]
    spec.ranges = [_placed(f"{where} {d.key}", d, spec.plant, laws) for d in spec.ranges]
    combos = [dict(zip([d.key for d in spec.grid], c))
              for c in itertools.product(*[d.values for d in spec.grid])] or [{}]
    spec.conditions = [{**g, **sample} for g in combos for sample in random_samples(spec) or [{}]]
    spec.dimensions = {d.key: d for d in spec.grid + spec.ranges}
    spec.robust = spec.kind == "tune"


def _placed(where: str, dim: Dimension, plant: dict, laws: list[dict]) -> Dimension:
    """``dim`` with its node: plant_node's parameter, else controller_node's (of every law);
    checked by setting its first value."""
    from plant_sim_ros.plant import RUNTIME, STRUCTURE

    plant_has = dim.name in STRUCTURE + RUNTIME
    law_has = all(dim.name in _law_names(law) for law in laws)
    node = dim.node or ("plant" if plant_has and not law_has else "law" if law_has and not plant_has
                        else "")
    if not dim.node and plant_has and law_has:
        raise SpecError(f"{where}: both plant_node and controller_node have {dim.name}: "
                        f"write plant.{dim.key} or law.{dim.key}")
    if not node or (node == "plant" and not plant_has) or (node == "law" and not law_has):
        lacking = [law.get("controller", "composite") for law in laws
                   if dim.name not in _law_names(law)]
        raise SpecError(f"{where}: {dim.name} is no plant_node parameter and no controller_node "
                        f"parameter of {', '.join(lacking) or 'the law'}")
    dim = replace(dim, node=node)
    first = dim.values[0] if dim.values else dim.low
    if node == "plant":
        probe = copy.deepcopy(plant)
        apply_value(probe, dim, first, where)
        _check_plant(where, probe)
        return dim
    for law in laws:
        if dim.index is not None and not isinstance(law.get(dim.name), list):
            law[dim.name] = law_gain_values(law)[3].get(dim.name, law.get(dim.name))
        apply_value(copy.deepcopy(law), dim, first, where)
    return dim


def _law_names(law: dict) -> set:
    _, gains_type, robot, _ = law_gain_values(law)
    return ({f.name for f in gain_fields(gains_type, robot.n)} | set(LAW_STRUCTURE)
            | {"effort_limit"})


def random_samples(spec: Spec) -> list[dict]:
    """``spec.samples`` draws from numpy ``default_rng(sample_seed)``, uniform in [low, high]
    (log-uniform with ``log``; integers with ``integer``), the same for every candidate and grid
    point (common random numbers)."""
    rng = np.random.default_rng(spec.sample_seed)
    samples = []
    for _ in range(spec.samples):
        sample = {}
        for d in spec.ranges:
            if d.integer:
                sample[d.key] = int(rng.integers(int(d.low), int(d.high) + 1))
            elif d.log:
                sample[d.key] = float(np.exp(rng.uniform(np.log(d.low), np.log(d.high))))
            else:
                sample[d.key] = float(rng.uniform(d.low, d.high))
        samples.append(sample)
    return samples


def _objectives(t: dict) -> Objectives:
    names = t.get("objectives", ["objective"])
    if not isinstance(names, list) or not names or len(set(map(str, names))) != len(names):
        raise SpecError(f"tune.objectives: expected a list of different metric names, "
                        f"got {names!r}")
    for n in names:
        if n not in METRICS + ("objective",):
            raise SpecError(f"tune.objectives: unknown metric {n!r} (one of "
                            f"{', '.join(METRICS)}, objective)")
    reduce = t.get("reduce", "worst")
    if isinstance(reduce, dict):
        q = _keys("tune.reduce", reduce, ("quantile",), ("quantile",))["quantile"]
        if not isinstance(q, (int, float)) or isinstance(q, bool) or not 0 < q < 1:
            raise SpecError(f"tune.reduce.quantile: expected a number in (0, 1), got {q!r}")
        reduce = float(q)
    elif reduce not in REDUCTIONS:
        raise SpecError(f"tune.reduce: {reduce!r}: one of worst, mean, {{quantile: q}}")
    sampler = t.get("sampler", "tpe")
    if sampler not in ("tpe", "nsga2"):
        raise SpecError(f"tune.sampler: {sampler!r}: one of tpe, nsga2")
    population = _integer("tune.population", t.get("population", 0 if sampler == "tpe" else 10),
                          0 if sampler == "tpe" else 2)
    if population and sampler == "tpe":
        raise SpecError("tune.population: only for sampler nsga2")
    least, within = "", ()
    if len(names) > 1:
        if "choose" not in t:
            raise SpecError("tune.choose: a multi-objective tune names its pick on the front, e.g. "
                            f"{{least: {names[-1]}, within: {{{names[0]}: 0.1}}}}")
        c = _keys("tune.choose", t["choose"], ("least", "within"), ("least",))
        least = c["least"]
        w = _keys("tune.choose.within", c.get("within", {}), tuple(names))
        within = tuple((k, _number(f"tune.choose.within.{k}", v)) for k, v in w.items())
        if least not in names:
            raise SpecError(f"tune.choose.least: {least!r} is not one of the objectives {names}")
    elif "choose" in t:
        raise SpecError("tune.choose: only for two or more objectives")
    return Objectives(tuple(names), reduce, least, within, sampler, population)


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

