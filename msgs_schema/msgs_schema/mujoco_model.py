"""The MuJoCo model of a robot description: what the plant simulates and the controller checks.

One function for the plant (plant_sim_ros), the controller's model check, live_view and the
renderer, so that all of them simulate or draw the same thing:
- an MJCF file compiles as written;
- a URDF compiles from ``robot_descriptions.mujoco_urdf_text`` (meshes resolved, DAE visuals
  swapped for their STL twins, inertias as written), then gets one motor per driven joint with
  the URDF's ``<limit effort>`` as its ``ctrlrange`` (URDFs declare no actuators; MuJoCo's URDF
  reader takes ``<dynamics damping friction>`` as joint damping and frictionloss). Its
  collision geoms go to group 3 (hidden) and, with ``contacts=False``, collide with nothing; a
  light and a floor of visual geoms (no mass, no contact) are added for the renderer and the
  viewer, which a URDF leaves dark;
- locked joints (``RobotDescription.locked``) are removed: the child body is welded to its
  parent at the locked position (its frame moved by the joint's rotation about, or translation
  along, its axis), the joint's actuators and joint equalities (URDF ``<mimic>``) go with it.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .robot_descriptions import (
    DescriptionError, RobotDescription, describe, mujoco_urdf_text, urdf_effort_limits,
)

COLLISION_GROUP = 3
"""Geom group of a URDF's collision geoms (MuJoCo's viewer and renderer show groups 0-2)."""


def _light_and_floor(spec: mujoco.MjSpec) -> None:
    """A light from above and a grey floor (group 1, no contact, no mass) under a URDF arm."""
    spec.worldbody.add_light(name="top", pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0],
                             diffuse=[0.7, 0.7, 0.7], castshadow=False)
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.5, 1.5, 0.01],
                            rgba=[0.45, 0.47, 0.5, 1.0], group=1, contype=0, conaffinity=0)
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]


def _weld_at(spec: mujoco.MjSpec, joint: mujoco.MjsJoint, position: float) -> None:
    """Remove ``joint``, its body fixed where the joint at ``position`` puts it."""
    body = joint.parent
    axis = np.asarray(joint.axis, float) / np.linalg.norm(joint.axis)
    if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
        turn = np.zeros(4)
        mujoco.mju_axisAngle2Quat(turn, axis, position - joint.ref)
        # the body frame turned about the joint's axis through the joint's anchor (body frame)
        anchor = np.asarray(joint.pos, float)
        moved = np.zeros(3)
        mujoco.mju_rotVecQuat(moved, -anchor, turn)
        shift = anchor + moved
        world_shift = np.zeros(3)
        mujoco.mju_rotVecQuat(world_shift, shift, np.asarray(body.quat, float))
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, np.asarray(body.quat, float), turn)
        body.pos = np.asarray(body.pos, float) + world_shift
        body.quat = quat
    elif joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        step = np.zeros(3)
        mujoco.mju_rotVecQuat(step, axis * (position - joint.ref), np.asarray(body.quat, float))
        body.pos = np.asarray(body.pos, float) + step
    else:
        raise DescriptionError(f"joint {joint.name!r}: only hinge and slide joints can be locked")
    spec.delete(joint)


def mujoco_spec(description: RobotDescription, contacts: bool = False) -> mujoco.MjSpec:
    """The editable MuJoCo model of ``description`` (see the module's docstring)."""
    if description.format == "urdf":
        text, _ = mujoco_urdf_text(description)
        spec = mujoco.MjSpec.from_string(text)
        spec.modelname = description.name
        _light_and_floor(spec)
        for geom in spec.geoms:
            if geom.contype or geom.conaffinity:  # a collision geom of the URDF
                geom.group = COLLISION_GROUP
                if not contacts:
                    geom.contype = geom.conaffinity = 0
    else:
        spec = mujoco.MjSpec.from_file(str(description.path))
    joints = {j.name: j for j in spec.joints}
    for name, position in description.locked.items():
        if name not in joints:
            raise DescriptionError(f"{description.path.name}: no joint {name!r} to lock")
        for equality in list(spec.equalities):
            if equality.type == mujoco.mjtEq.mjEQ_JOINT and name in (equality.name1, equality.name2):
                spec.delete(equality)
        for actuator in list(spec.actuators):
            if actuator.target == name:
                spec.delete(actuator)
        _weld_at(spec, joints.pop(name), float(position))
    if description.format == "urdf":
        limits = urdf_effort_limits(description)
        for name in joints:  # model order: the spec lists joints depth first, as MuJoCo does
            limit = limits.get(name)
            spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              gear=[1, 0, 0, 0, 0, 0], ctrllimited=limit is not None,
                              ctrlrange=[-limit, limit] if limit is not None else [0, 0])
    return spec


def compile_spec(spec: mujoco.MjSpec, description: RobotDescription) -> mujoco.MjModel:
    """``spec.compile()``, MuJoCo's refusal as a DescriptionError naming the file."""
    try:
        return spec.compile()
    except ValueError as err:
        raise DescriptionError(f"{description.path.name}: MuJoCo refuses it: {err}") from None


def mujoco_model(name_or_path: str | Path | RobotDescription, contacts: bool = False
                 ) -> mujoco.MjModel:
    """The compiled MuJoCo model of a model name, a path or a description."""
    description = (name_or_path if isinstance(name_or_path, RobotDescription)
                   else describe(name_or_path))
    return compile_spec(mujoco_spec(description, contacts), description)
