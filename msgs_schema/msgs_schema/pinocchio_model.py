"""Pinocchio's model of a robot description: the controller's and the trajectory's dynamics.

The same file MuJoCo simulates (``msgs_schema.mujoco_model``): an MJCF through
``buildModelFromMJCF`` (which ignores ``<option gravity>``: callers that need it copy MuJoCo's),
a URDF through ``buildModelFromUrdf`` (the inertial model only: no mesh is read). Locked joints
(``RobotDescription.locked``, e.g. Panda's fingers) are removed by ``buildReducedModel`` at
their locked positions, as the plant welds them.
"""
from __future__ import annotations

from pathlib import Path

import pinocchio as pin

from .robot_descriptions import DescriptionError, RobotDescription, describe


def pinocchio_model(name_or_path: str | Path | RobotDescription) -> pin.Model:
    """Pinocchio's model of a model name, a path or a description, locked joints removed."""
    description = (name_or_path if isinstance(name_or_path, RobotDescription)
                   else describe(name_or_path))
    path = str(description.path)
    model = (pin.buildModelFromUrdf(path) if description.format == "urdf"
             else pin.buildModelFromMJCF(path))
    if not description.locked:
        return model
    reference = pin.neutral(model)
    locked = []
    for name, position in description.locked.items():
        joint = model.getJointId(name)
        if joint >= model.njoints:
            raise DescriptionError(f"{description.path.name}: no joint {name!r} to lock")
        reference[model.joints[joint].idx_q] = position
        locked.append(joint)
    return pin.buildReducedModel(model, locked, reference)
