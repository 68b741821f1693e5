"""The core objects of one experiment from node parameters, without rclpy.

The law registry (``LAWS``) and the mapping between a law's gains dataclass and its
controller_node parameters (``gain_fields``, ``make_gains``) live here, so that the node, the
in-process tests and the studies build a law, a plant and a reference from the same parameter
values the same way:

- ``build_law(values)``: controller_node (``controller``, ``model``, ``control_period`` and one
  value per gains field; a missing field takes its default, integers are taken where doubles
  are declared); refused gains raise ``GainsRefused`` with the law's reason;
- ``build_plant(values)``: plant_node (structure parameters, then the run-time ones applied,
  then reset; the node's default effort limit is the model's ctrlrange, else 1e9);
- ``build_reference(values)``: trajectory_node (``trajectory``, ``model``, the generator's data,
  ``start_time`` and ``time_scale``).

``ros_parameters(path, node)`` reads the ``ros__parameters`` of a parameter file.
"""
from __future__ import annotations

from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

from .laws.adaptive import ADAPTIVE_LAWS
from .laws.pid_family import PID_LAWS
from .model.robot_model import RobotModel

LAWS = {**ADAPTIVE_LAWS, **PID_LAWS}
"""Law name -> (law class, gains dataclass): the values of the ``controller`` parameter."""

LAW_STRUCTURE = ("controller", "model", "control_period", "latest_state_only")
"""controller_node parameters besides the gains."""
PLANT_STRUCTURE = ("model", "mode", "control_period", "physics_dt", "seed", "stop_after",
                   "wait_for_subscribers", "mass_schedule_body", "mass_schedule")
PLANT_RUNTIME = ("initial_position", "initial_velocity", "effort_limit", "command_timeout",
                 "timeout_action", "resend_period", "joint_damping", "disturbance",
                 "position_noise_std", "encoder_resolution", "publish_velocity",
                 "spring_stiffness", "joint_friction")
"""plant_node parameters (structure: fixed for the node's life; run time: settable later)."""
TRAJECTORY_TIMING = ("start_time", "time_scale", "publish_ahead")
"""trajectory_node parameters besides ``trajectory``, ``model`` and the generator's data."""
COMMON = ("use_sim_time",)
NO_EFFORT_LIMIT = 1e9
"""plant_node's effort limit of an actuator without ctrlrange (none in practice)."""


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


def _kind(default: Any) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "integer"
    if isinstance(default, float):
        return "double"
    if isinstance(default, str):
        return "string"
    return "double_array"


def _default(f) -> Any:
    return f.default_factory() if f.default is MISSING else f.default


def gain_fields(gains_type, n: int) -> list[GainField]:
    """One parameter per field of a gains dataclass. Array lengths ("joints", "parameters") and
    broadcasting are the law's to check in ``validate_gains``."""
    out = []
    for f in fields(gains_type):
        meta, default = f.metadata, _default(f)
        kind = _kind(default)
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


def law_gain_values(values: dict) -> tuple[type, type, RobotModel, dict]:
    """(law class, gains type, robot, every gain value as the node holds it) of controller_node
    parameter ``values``; unknown names raise ValueError."""
    name = values.get("controller", "composite")
    if name not in LAWS:
        raise ValueError(f"unknown law {name!r}: one of {', '.join(LAWS)}")
    law_type, gains_type = LAWS[name]
    robot = RobotModel(values.get("model", "tr_robot"))
    specs = gain_fields(gains_type, robot.n)
    unknown = sorted(set(values) - {s.name for s in specs} - set(LAW_STRUCTURE) - set(COMMON))
    if unknown:
        raise ValueError(f"{name} has no parameter {', '.join(unknown)}")
    gains = {s.name: as_kind(s.kind, values.get(s.name, s.default)) for s in specs}
    return law_type, gains_type, robot, gains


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


def build_law(values: dict):
    """The control law controller_node builds from its parameter ``values``."""
    law_type, gains_type, robot, gains = law_gain_values(values)
    dt = float(values.get("control_period", 0.001))
    return law_type(robot, check_gains(law_type, gains_type, robot, gains, dt), dt)


def build_plant(values: dict):
    """The MuJoCo plant plant_node builds from its parameter ``values`` (its sequence: the
    structure, then every run-time parameter applied, then reset)."""
    from plant_sim_ros.plant import MassSchedule, MujocoPlant

    unknown = sorted(set(values) - set(PLANT_STRUCTURE) - set(PLANT_RUNTIME) - set(COMMON))
    if unknown:
        raise ValueError(f"plant_node has no parameter {', '.join(unknown)}")
    if values.get("mode", "lockstep") != "lockstep":
        raise ValueError("the in-process plant is the lockstep plant (mode: lockstep)")
    schedule = None
    if values.get("mass_schedule_body"):
        mean, amplitude, omega = (float(v) for v in values.get("mass_schedule", [2.0, 1.0, 0.5]))
        schedule = MassSchedule(values["mass_schedule_body"], mean, amplitude, omega)
    plant = MujocoPlant(values.get("model", "tr_robot"),
                        control_period=float(values.get("control_period", 0.001)),
                        physics_dt=float(values.get("physics_dt", 0.001)),
                        mass_schedule=schedule, seed=int(values.get("seed", 0)))
    m = plant.model
    limited = m.actuator_ctrllimited.astype(bool)
    default_limit = np.where(limited, np.abs(m.actuator_ctrlrange).max(axis=1), NO_EFFORT_LIMIT)
    plant.set_initial_state(values.get("initial_position"), values.get("initial_velocity"))
    plant.set_effort_limit(values.get("effort_limit", default_limit.tolist()))
    plant.set_joint_damping(values.get("joint_damping", m.dof_damping.tolist()))
    plant.set_joint_friction(values.get("joint_friction", m.dof_frictionloss.tolist()))
    plant.set_disturbance(values.get("disturbance"))
    plant.set_measurement(values.get("position_noise_std"), values.get("encoder_resolution"))
    if "spring_stiffness" in values:
        plant.set_spring_stiffness(float(values["spring_stiffness"]))
    if not values.get("publish_velocity", True):
        raise ValueError("publish_velocity false (positions only) needs the observer; "
                         "the in-process runner takes the plant's velocity")
    plant.reset()
    return plant


def build_reference(values: dict):
    """The reference schedule trajectory_node builds from its parameter ``values``."""
    from trajectory_ros.generators import Schedule, TRAJECTORIES, default_data, make_trajectory

    name, model = values.get("trajectory", "tr_circle"), values.get("model", "tr_robot")
    if name not in TRAJECTORIES:
        raise ValueError(f"unknown trajectory {name!r}: one of {', '.join(TRAJECTORIES)}")
    keys = default_data(name, model)
    unknown = sorted(set(values) - set(keys) - set(TRAJECTORY_TIMING) - set(COMMON)
                     - {"trajectory", "model"})
    if unknown:
        raise ValueError(f"trajectory_node ({name}) has no parameter {', '.join(unknown)}")
    data = {key: values[key] for key in keys if key in values}
    return Schedule(make_trajectory(name, model, **data), float(values.get("start_time", 0.0)),
                    float(values.get("time_scale", 1.0)))
