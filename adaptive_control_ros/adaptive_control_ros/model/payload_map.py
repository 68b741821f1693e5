"""Where a payload on the tool shows in the base parameters, and the mass an estimate implies.

A payload of mass ``m``, centre of mass ``c`` and inertia ``I_c`` (about ``c``, in the tool
frame) welded to the tool frame adds to the standard parameters of the tool's joint only:
``pi' = pi + d_pi`` with ``d_pi`` the payload's ten dynamic parameters at that joint's frame
(Pinocchio ``Model.appendBodyToJoint``, as the plant welds it: plant_sim_ros/payload.py). The
base parameters move by ``d_beta = B d_pi`` (``regressor.base_reduction``): on the UR5 18 of the
36 (every combination that holds ``m_wrist_3_joint``, ``my_wrist_3_joint``, ...; e.g.
``mz_shoulder_lift_joint + 0.425 m_elbow_joint + ... + 0.425 m_wrist_3_joint`` by 0.425 m).

For a payload of that shape (c and I_c / m fixed) ``d_beta`` is proportional to ``m``. The
mass an estimate ``a^`` implies is its change from the model's ``beta_0`` read along that
direction, the least-squares ``m^`` of ``a^ - beta_0 = m^ d_beta / m``:

    m^ = m (a^ - beta_0) . d_beta / |d_beta|^2.

What the estimate changed across ``d_beta`` (another load, or parameters wandering under poor
excitation) is left out of ``m^``; ``orthogonal_fraction`` says how much of the change that is.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

from .regressor import Regressor
from .robot_model import RobotModel


def payload_base_change(robot: RobotModel, mass: float, com: Sequence[float], inertia: np.ndarray,
                        frame: str = "") -> np.ndarray:
    """d_beta: the base parameters of ``robot`` with the payload appended to ``frame`` (default
    the description's tool frame) minus those without (friction, armature: unchanged)."""
    frame = frame or robot.description.tool_frame
    if not frame or not robot.model.existFrame(frame):
        raise ValueError(f"payload frame {frame!r} is not a frame of {robot.path.name}")
    placement = robot.model.frames[robot.model.getFrameId(frame)]
    joint = placement.parentJoint
    if joint == 0:
        raise ValueError(f"payload frame {frame!r} is on the fixed base: no joint carries it")
    regressor = Regressor(robot)
    loaded = robot.model.copy()
    loaded.appendBodyToJoint(joint, pin.Inertia(float(mass), np.asarray(com, float),
                                                np.asarray(inertia, float).reshape(3, 3)),
                             placement.placement)
    d_pi = np.zeros(regressor.structure.base_matrix.shape[1])
    for j in range(1, loaded.njoints):
        d_pi[10 * (j - 1):10 * j] = (loaded.inertias[j].toDynamicParameters()
                                     - robot.model.inertias[j].toDynamicParameters())
    return regressor.structure.base_matrix @ d_pi


def implied_mass(estimates: np.ndarray, beta0: np.ndarray, d_beta: np.ndarray, mass: float) -> np.ndarray:
    """m^ of each row of ``estimates`` (module docstring)."""
    return mass * (np.asarray(estimates) - beta0) @ d_beta / (d_beta @ d_beta)


def orthogonal_fraction(estimate: np.ndarray, beta0: np.ndarray, d_beta: np.ndarray) -> float:
    """|part of (a^ - beta_0) across d_beta| / |a^ - beta_0| (0: all along the payload)."""
    change = np.asarray(estimate) - beta0
    norm = np.linalg.norm(change)
    if norm == 0:
        return 0.0
    along = (change @ d_beta) / (d_beta @ d_beta) * d_beta
    return float(np.linalg.norm(change - along) / norm)
