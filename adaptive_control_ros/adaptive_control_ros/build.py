"""The core objects of one experiment from node parameters, without rclpy: one way to build
each, shared by the nodes, the runner's users (tests, studies, benchmarks).

The law registry (``LAWS``) and the mapping between a law's gains dataclass and its
controller_node parameters (``gain_fields``, ``make_gains``) live here. One factory per core
object, each from the node's parameter values (a params file's ``ros__parameters``; a missing
name takes the node's default, an unknown one raises ValueError):

- ``build_law(values)``: controller_node (``controller``, ``model``, ``control_period``,
  ``effort_limit`` and one value per gains field; integers are taken where doubles are
  declared); refused gains raise ``GainsRefused`` with the law's reason; controller_node builds
  its law with it;
- ``build_plant(values)`` = ``MujocoPlant.from_parameters`` (plant_sim_ros.plant; plant_node
  builds with its ``from_structure`` and ``apply_parameters``);
- ``build_reference(values)`` = ``Schedule.from_parameters`` (trajectory_ros.generators, which
  trajectory_node starts from);
- ``build_observer(values)`` = ``JointObserver.from_parameters`` (estimation.observer, which
  observer_node builds with).

``ros_parameters(path, node)`` reads the ``ros__parameters`` of a parameter file.
"""
from __future__ import annotations

from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

from msgs_schema.values import kind_of, per_joint
from msgs_schema.robot_descriptions import NO_EFFORT_LIMIT

from .laws.adaptive import ADAPTIVE_LAWS
from .laws.kernels import warm_up
from .laws.pid_family import PID_LAWS
from .model.robot_model import RobotModel
from .model.transmission import joints_error

LAWS = {**ADAPTIVE_LAWS, **PID_LAWS}
"""Law name -> (law class, gains dataclass): the values of the ``controller`` parameter."""

LAW_STRUCTURE = ("controller", "model", "control_period", "latest_state_only", "joints")
"""controller_node parameters fixed for the node's life (besides the gains and ``effort_limit``;
``joints`` orders the commands, not the law: ``model.transmission``)."""
COMMON = ("use_sim_time",)


class GainsRefused(ValueError):
    """Gains that the law's ``validate_gains`` (or a field's range) refuses; the message says why."""


@dataclass(frozen=True)
class GainField:
    """One field of a gains dataclass as a node parameter (laws.py convention)."""

    name: str
    kind: str  # bool, integer, double, string, double_array
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    read_only: bool = False
    choices: Optional[tuple] = None


def _default(f) -> Any:
    return f.default_factory() if f.default is MISSING else f.default


def gain_fields(gains_type, n: int) -> list[GainField]:
    """One parameter per field of a gains dataclass. Array lengths ("joints", "parameters") and
    broadcasting are the law's to check in ``validate_gains``."""
    out = []
    for f in fields(gains_type):
        meta, default = f.metadata, _default(f)
        kind = kind_of(default)
        text = meta.get("description", f.name)
        length = meta.get("length")
        if length == "joints":
            text += f" [{n} values, one per joint, or one for all]"
        elif length == "parameters":
            text += " [one value per parameter a_i (listed at start-up), or one for all]"
        elif isinstance(length, int):
            text += f" [{length} values]"
        out.append(GainField(
            f.name, kind, list(default) if kind == "double_array" else default, text,
            low=meta.get("low"), high=meta.get("high"), read_only=meta.get("read_only", False),
            choices=tuple(meta["choices"]) if "choices" in meta else None,
        ))
    return out


def make_gains(gains_type, values: dict):
    """The gains dataclass from parameter values (arrays in the type of the field's default)."""
    kwargs = {}
    for f in fields(gains_type):
        value = values[f.name]
        default = _default(f)
        kwargs[f.name] = type(default)(value) if isinstance(default, (list, tuple)) else value
    return gains_type(**kwargs)


def as_kind(kind: str, value):
    """A parameter value as the node holds it (integers become doubles where declared)."""
    if kind == "double":
        return float(value)
    if kind == "double_array":
        return [float(v) for v in value]
    return value


def ros_parameters(path: Path | str, node: str) -> dict:
    """The ``ros__parameters`` of ``node`` (or of ``/**``) in a parameter file."""
    content = yaml.safe_load(Path(path).read_text()) or {}
    entry = content.get(node, content.get("/" + node, content.get("/**")))
    if entry is None or "ros__parameters" not in entry:
        raise ValueError(f"{path}: no ros__parameters for {node} or /**")
    return dict(entry["ros__parameters"])


def law_gain_values(values: dict, robot: Optional[RobotModel] = None
                    ) -> tuple[type, type, RobotModel, dict]:
    """(law class, gains type, robot, every gain value as the node holds it) of controller_node
    parameter ``values`` (``robot``: the model already read); unknown names raise ValueError."""
    name = values.get("controller", "composite")
    if name not in LAWS:
        raise ValueError(f"unknown law {name!r}: one of {', '.join(LAWS)}")
    law_type, gains_type = LAWS[name]
    robot = robot or RobotModel(values.get("model", "tr_robot"))
    specs = gain_fields(gains_type, robot.n)
    unknown = sorted(set(values) - {s.name for s in specs} - set(LAW_STRUCTURE) - set(COMMON)
                     - {"effort_limit"})
    if unknown:
        raise ValueError(f"{name} has no parameter {', '.join(unknown)}")
    gains = {s.name: as_kind(s.kind, values.get(s.name, s.default)) for s in specs}
    return law_type, gains_type, robot, gains


def effort_limit_spec(robot: RobotModel) -> GainField:
    """controller_node's ``effort_limit``: the actuators' limit per joint the anti-windup of the
    PID family conditions its integral on (default: the MJCF ctrlrange, ``NO_EFFORT_LIMIT``
    where none, as plant_node's)."""
    limit = robot.effort_limit()
    return GainField("effort_limit", "double_array",
                     np.where(np.isfinite(limit), limit, NO_EFFORT_LIMIT).tolist(),
                     f"largest |effort| per joint the actuators apply [{robot.n} values, one per "
                     "joint, or one for all; default: the MJCF actuator ctrlrange, "
                     f"{NO_EFFORT_LIMIT:g} where none]: the PID family's anti-windup freezes the "
                     "integral where the command exceeds it", low=1e-9, high=NO_EFFORT_LIMIT)


def check_gains(law_type, gains_type, robot: RobotModel, gains: dict, dt: float):
    """The gains dataclass of ``gains`` once the fields' ranges and the law's
    ``validate_gains`` accept them, as controller_node checks every set; else GainsRefused."""
    for s in gain_fields(gains_type, robot.n):
        value = gains[s.name]
        if s.kind in ("double", "double_array", "integer"):
            v = np.asarray(value, dtype=float)
            if (s.low is not None and np.any(v < s.low)) or (s.high is not None and np.any(v > s.high)):
                raise GainsRefused(f"{s.name} = {value} outside [{s.low}, {s.high}]")
        if s.choices and value not in s.choices:
            raise GainsRefused(f"{s.name} = {value!r}: one of {', '.join(s.choices)}")
    try:
        made = make_gains(gains_type, gains)
        law_type.validate_gains(made, robot, dt)
    except (ValueError, TypeError) as err:
        raise GainsRefused(str(err)) from None
    return made


def build_law(values: dict, robot: Optional[RobotModel] = None):
    """The control law controller_node builds from its parameter ``values`` (``robot``: the
    model of ``values["model"]`` already read). Gains accepted but clamped to the
    sampled-data limit (``limit_action: clamp``) leave ``validate_gains``' warning in
    ``law.warning`` (the node logs it; ``runner.run_closed_loop`` copies it into its log);
    refused gains raise GainsRefused; ``joints`` the model does not have raise ValueError, as
    the node refuses them (they order its commands, not the law)."""
    law_type, gains_type, robot, gains = law_gain_values(values, robot)
    reason = joints_error(values.get("joints", robot.joint_names), robot.joint_names)
    if reason:
        raise ValueError(reason)
    dt = float(values.get("control_period", 0.001))
    law = law_type(robot, check_gains(law_type, gains_type, robot, gains, dt), dt)
    limit = values.get("effort_limit", effort_limit_spec(robot).default)
    law.set_effort_limit(per_joint("effort_limit", limit, robot.n))
    warm_up(law)  # its compiled kernels loaded (or compiled) now, not at the first step
    return law


def build_plant(values: dict):
    """The MuJoCo plant plant_node builds from its parameter ``values``
    (``plant_sim_ros.plant.MujocoPlant.from_parameters``)."""
    from plant_sim_ros.plant import MujocoPlant

    return MujocoPlant.from_parameters(values)


def build_reference(values: dict):
    """The reference schedule trajectory_node builds from its parameter ``values``
    (``trajectory_ros.generators.Schedule.from_parameters``)."""
    from trajectory_ros.generators import Schedule

    return Schedule.from_parameters(values)


def build_observer(values: dict):
    """The observer observer_node builds from its parameter ``values``
    (``estimation.observer.JointObserver.from_parameters``)."""
    from .estimation.observer import JointObserver

    return JointObserver.from_parameters(values)
