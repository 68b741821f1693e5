"""Kinematics of the robot models, read from their MJCF or URDF files by Pinocchio (no second
model).

``ToolKinematics``: position of a tool frame (an MJCF ``<site>``, which Pinocchio names as an
operational frame), its translational Jacobian J(q) and drift J'(q, q') q', and the inverse
kinematics of a 3-joint arm: Newton on the frame placement, then q' = J^-1 x' and
q'' = J^-1 (x'' - J' q') (Choi 2003 and Nicosia-Tomei 1993 turn their Cartesian paths into joint
paths this way). ``joint_limits``: the position and velocity limits the description declares
(the defaults of the Fourier excitation path).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from msgs_schema.pinocchio_model import pinocchio_model

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _norm(v: np.ndarray) -> float:
    """||v||, computed as numpy.linalg.norm computes it (sqrt(v . v)), without its checks."""
    return math.sqrt(v.dot(v))


def load_model(model: str | Path) -> pin.Model:
    """Pinocchio model of a robot given by name or an MJCF or URDF path (locked joints removed)."""
    return pinocchio_model(model)


def joint_names(model: str | Path) -> list[str]:
    """The model's joint names in joint order (the order of q)."""
    pin_model = load_model(model)
    return [pin_model.names[i] for i in range(1, pin_model.njoints)]


def joint_limits(model: str | Path) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    """(joint names, lowest and highest positions, largest |velocity|) in joint order, as the
    description declares them (URDF ``<limit>``, MJCF ``range``); +-inf where it declares none."""
    pin_model = load_model(model)
    names = [pin_model.names[i] for i in range(1, pin_model.njoints)]
    return (names, pin_model.lowerPositionLimit.copy(), pin_model.upperPositionLimit.copy(),
            pin_model.velocityLimit.copy())


def link_length(model: str | Path, joint: str, body: str) -> float:
    """Distance from ``joint`` to the origin of ``body`` carried by it (the TR-robot's l)."""
    pin_model = load_model(model)
    if not pin_model.existJointName(joint) or not pin_model.existFrame(body):
        raise ValueError(f"model {model!r} has no joint {joint!r} carrying a body {body!r}")
    frame = pin_model.frames[pin_model.getFrameId(body)]
    if frame.parentJoint != pin_model.getJointId(joint):
        raise ValueError(f"body {body!r} of model {model!r} is not carried by joint {joint!r}")
    return float(np.linalg.norm(frame.placement.translation))


class ToolKinematics:
    """Tool position, Jacobian and inverse kinematics of a 3-joint arm, from its MJCF file."""

    tolerance = 1e-13
    """Newton stops when the tool is this close to the target (m)."""

    def __init__(self, model: str | Path = "arm3", frame: str = "tool"):
        self.model = load_model(model)
        self.data = self.model.createData()
        self.joint_names = [self.model.names[i] for i in range(1, self.model.njoints)]
        if not self.model.existFrame(frame):
            raise ValueError(f"model {model!r} has no frame (MJCF site or body) named {frame!r}")
        if self.model.nq != 3 or self.model.nv != 3:
            raise ValueError(
                f"model {model!r} has {self.model.nv} joints: a Cartesian tool path needs exactly 3"
            )
        self.frame_id = self.model.getFrameId(frame)
        self._zero = np.zeros(self.model.nv)

    def position_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool position x(q) and its translational Jacobian J(q) (3 x 3, world axes)."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _WORLD_ALIGNED)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return placement.translation.copy(), J[:3]

    def drift(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """J'(q, q') q': the tool's classical acceleration at q'' = 0."""
        pin.forwardKinematics(self.model, self.data, q, dq, self._zero)
        return pin.getFrameClassicalAcceleration(
            self.model, self.data, self.frame_id, _WORLD_ALIGNED
        ).linear

    def smallest_singular_value(self, q: np.ndarray) -> float:
        """sigma_min(J(q)) (m/rad): zero at a singularity."""
        return float(np.linalg.svd(self.position_jacobian(q)[1], compute_uv=False)[-1])

    def solve_position(
        self, x: np.ndarray, q_guess: np.ndarray, max_iterations: int = 100, max_step: float = 0.5,
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Newton on x(q) = x from ``q_guess`` (steps clipped to ``max_step`` rad).

        Returns (q, J(q), residual ||x(q) - x||); a residual above ``tolerance`` means no
        convergence (a target out of reach, or a guess on the far side of a singularity).
        """
        q = np.array(q_guess, dtype=float)
        for _ in range(max_iterations):
            pos, J = self.position_jacobian(q)
            error = x - pos
            residual = _norm(error)
            if residual <= self.tolerance:
                return q, J, residual
            try:
                step = np.linalg.solve(J, error)
            except np.linalg.LinAlgError:
                break
            norm = _norm(step)
            if norm > max_step:
                step *= max_step / norm
            q += step
        pos, J = self.position_jacobian(q)
        return q, J, _norm(x - pos)

    def joint_motion(
        self, x: np.ndarray, dx: np.ndarray, ddx: np.ndarray, q_guess: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q', q'') of a tool motion (x, x', x''): q' = J^-1 x', q'' = J^-1 (x'' - J' q').

        Raises ValueError when Newton does not reach ``tolerance`` from ``q_guess``.
        """
        q, J, residual = self.solve_position(x, q_guess)
        if residual > self.tolerance:
            raise ValueError(f"inverse kinematics of {np.round(x, 6).tolist()} leaves {residual:.3g} m")
        J_inv = np.linalg.inv(J)
        dq = J_inv @ dx
        ddq = J_inv @ (ddx - self.drift(q, dq))
        return q, dq, ddq
