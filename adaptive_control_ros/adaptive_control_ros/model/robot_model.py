"""The controller's robot model: the MJCF or URDF file the plant simulates, read by Pinocchio.

``pinocchio.buildModelFromMJCF`` ignores ``<option gravity>``, so gravity is copied from the
file (through MuJoCo, which parses it); a URDF is read by ``buildModelFromUrdf`` (MuJoCo's
default gravity, as the plant's). Locked joints (``RobotDescription.locked``: Panda's fingers)
are removed by ``buildReducedModel`` at their locked positions, as the plant welds them.
``RobotModel.check_against_mujoco`` compares the mass matrix and bias forces of Pinocchio's
model and of the plant's MuJoCo model (``msgs_schema.mujoco_model``) at random states; a model
where they disagree is refused.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from msgs_schema.mujoco_model import mujoco_model
from msgs_schema.pinocchio_model import pinocchio_model
from msgs_schema.robot_descriptions import RobotDescription, describe


class ModelMismatch(ValueError):
    """Pinocchio and MuJoCo read the same MJCF file differently."""


class RobotModel:
    """Pinocchio model and data of one MJCF robot, with its joint names in joint order."""

    def __init__(self, model: str | Path | RobotDescription, check: bool = True):
        self.description = model if isinstance(model, RobotDescription) else describe(model)
        self.path = self.description.path
        self.mj_model = mujoco_model(self.description)
        self.model = pinocchio_model(self.description)
        self.model.gravity.linear[:] = self.mj_model.opt.gravity
        self.data = self.model.createData()
        self.n = self.model.nv
        self.joint_names = [self.model.names[i] for i in range(1, self.model.njoints)]
        if self.model.nq != self.model.nv or self.n != self.mj_model.nv:
            raise ModelMismatch(
                f"{self.path.name}: Pinocchio reads {self.model.nv} joints, MuJoCo {self.mj_model.nv}"
                " (fixed-base chains of hinge and slide joints in one tree are supported)"
            )
        if check:
            self.check_against_mujoco()

    def tool_positions(self, positions) -> np.ndarray:
        """The tool frame's origin (``description.tool_frame``) in the base frame at each row of
        ``positions`` (joint positions in ``joint_names`` order), by Pinocchio's forward
        kinematics: the tool error of an experiment's analysis, not a control-path call."""
        frame = self.model.getFrameId(self.description.tool_frame)
        out = np.empty((len(positions), 3))
        for k, q in enumerate(positions):
            pin.framesForwardKinematics(self.model, self.data, q)
            out[k] = self.data.oMf[frame].translation
        return out

    def check_against_mujoco(self, samples: int = 5, tol: float = 1e-8, seed: int = 0) -> float:
        """Largest relative difference of M(q) and of the bias forces at random states."""
        m = self.mj_model
        d = mujoco.MjData(m)
        rng = np.random.default_rng(seed)
        worst = 0.0
        M_mj = np.zeros((self.n, self.n))
        for _ in range(samples):
            q, v = rng.uniform(-1, 1, self.n), rng.uniform(-1, 1, self.n)
            d.qpos[:], d.qvel[:] = q, v
            mujoco.mj_forward(m, d)
            mujoco.mj_fullM(m, d, M_mj)
            M_pin = pin.crba(self.model, self.data, q)
            M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
            bias_pin = pin.rnea(self.model, self.data, q, v, np.zeros(self.n))
            scale_M = max(1.0, np.abs(M_mj).max())
            scale_b = max(1.0, np.abs(d.qfrc_bias).max())
            err = max(
                np.abs(M_pin - M_mj).max() / scale_M,
                np.abs(bias_pin - d.qfrc_bias).max() / scale_b,
            )
            worst = max(worst, err)
        if worst > tol:
            raise ModelMismatch(
                f"{self.path.name}: Pinocchio and MuJoCo disagree by {worst:.3g} (relative) in "
                "the mass matrix or bias forces; the controller refuses this model"
            )
        return worst

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), symmetric, armature included."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def effort_limit(self) -> np.ndarray:
        """The largest |effort| per joint (joint order) its actuators apply: the MJCF actuator's
        ctrlrange times its gear where ``ctrllimited``, +inf on a joint without a limited
        actuator (the default of the controller's ``effort_limit``)."""
        m = self.mj_model
        limit = np.full(self.n, np.inf)
        for a in range(m.nu):
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_ctrllimited[a]:
                dof = int(m.jnt_dofadr[m.actuator_trnid[a, 0]])
                limit[dof] = np.abs(m.actuator_ctrlrange[a]).max() * abs(m.actuator_gear[a, 0])
        return limit
