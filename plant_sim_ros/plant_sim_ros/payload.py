"""A payload picked up and dropped by the tool, as a plant event (no rclpy).

The plant's model gets one extra body, ``tool_payload``, welded to the tool frame (``payload_frame``:
a body of the model; default the description's tool frame, UR5 ``tool0``, Panda
``panda_hand_tcp``, else the last body) with no mass. At the pick-up the body takes the
payload's mass ``m``, centre of mass ``c`` (in the tool frame) and inertia ``I_c`` about that
centre (principal axes from the eigen-decomposition of the full matrix); at the drop it is
massless again. The controller's model knows nothing of it: the payload is the unknown the
adaptive laws are for (report: the TR-robot payload; Universal_Robots_ROS2_Driver#1711).

MuJoCo computes the composite rigid-body inertia from ``body_mass``, ``body_ipos``,
``body_inertia`` and ``body_iquat`` at every step (``body_sameframe`` cleared, so that the moved
inertial frame is computed), so the change takes effect at the next step;
the mass is switched between two steps, so no momentum is exchanged (the arm's velocity is
continuous, its acceleration jumps).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

BODY = "tool_payload"
"""The payload body's name (the TR-robot's own ``payload`` body is its rod's end mass)."""
NEVER = -1.0
"""A pick-up or drop time that never comes."""


def inertia_matrix(values: Sequence[float]) -> np.ndarray:
    """I_c from 1 value (a sphere-like I on every axis), 3 (ixx, iyy, izz) or 6 (ixx, iyy, izz,
    ixy, ixz, iyz); ValueError unless symmetric positive semi-definite and physical
    (each principal moment at most the sum of the other two)."""
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size == 1:
        matrix = v[0] * np.eye(3)
    elif v.size == 3:
        matrix = np.diag(v)
    elif v.size == 6:
        xx, yy, zz, xy, xz, yz = v
        matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    else:
        raise ValueError(f"payload_inertia: {v.size} values; 1, 3 (ixx, iyy, izz) or 6 "
                         "(ixx, iyy, izz, ixy, ixz, iyz) expected")
    if not np.all(np.isfinite(matrix)):
        raise ValueError("payload_inertia: not finite")
    moments = np.linalg.eigvalsh(matrix)
    if moments[0] < -1e-12 or moments[2] > moments[0] + moments[1] + 1e-12:
        raise ValueError(f"payload_inertia: principal moments {np.round(moments, 9).tolist()} "
                         "are not those of a body (each >= 0 and at most the sum of the others)")
    return matrix


@dataclass(frozen=True)
class Payload:
    """A payload and when it is on the tool: picked up at ``attach_time``, dropped at
    ``drop_time`` (sim seconds; ``NEVER``: no such event; ``attach_time`` 0: carried from the
    start)."""

    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple = (0.0,)
    attach_time: float = NEVER
    drop_time: float = NEVER

    def __post_init__(self):
        if not np.isfinite(self.mass) or self.mass < 0:
            raise ValueError(f"payload_mass must be finite and >= 0, got {self.mass}")
        if len(self.com) != 3 or not np.all(np.isfinite(self.com)):
            raise ValueError(f"payload_com: 3 finite values (x, y, z in the tool frame), got {list(self.com)}")
        inertia_matrix(self.inertia)
        for name, t in (("payload_attach_time", self.attach_time), ("payload_drop_time", self.drop_time)):
            if not np.isfinite(t) or (t < 0 and t != NEVER):
                raise ValueError(f"{name} must be >= 0 (sim s) or {NEVER:g} (never), got {t}")
        if NEVER not in (self.attach_time, self.drop_time) and self.drop_time <= self.attach_time:
            raise ValueError(f"payload_drop_time {self.drop_time} must come after "
                             f"payload_attach_time {self.attach_time}")

    def attached_at(self, t: float) -> bool:
        """Whether the payload is on the tool at sim time ``t``."""
        on = self.attach_time != NEVER and t >= self.attach_time - 1e-12
        return on and not (self.drop_time != NEVER and t >= self.drop_time - 1e-12)

    def event_times(self) -> list[float]:
        return [t for t in (self.attach_time, self.drop_time) if t != NEVER]


def add_payload_body(spec: mujoco.MjSpec, frame: str) -> None:
    """The massless ``payload`` body welded to body ``frame`` of ``spec``."""
    names = [b.name for b in spec.bodies]
    if frame not in names:
        raise ValueError(f"payload_frame {frame!r} is not a body of the model (bodies: "
                         f"{', '.join(n for n in names if n)})")
    body = spec.body(frame).add_body(name=BODY)
    body.explicitinertial = True
    body.mass = 0.0
    body.inertia = [0.0, 0.0, 0.0]


def set_payload(model: mujoco.MjModel, body: int, payload: Payload, attached: bool) -> None:
    """The payload body's inertial: the payload's (attached) or none."""
    if not attached:
        model.body_mass[body] = 0.0
        model.body_inertia[body] = 0.0
        return
    # the inertial frame moves off the body frame: MuJoCo's kinematics, which skip the inertial
    # pose where the compiler found the two the same (body_sameframe), must compute it
    model.body_sameframe[body] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
    moments, axes = np.linalg.eigh(inertia_matrix(payload.inertia))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, axes.reshape(9))
    model.body_mass[body] = payload.mass
    model.body_ipos[body] = payload.com
    model.body_inertia[body] = np.maximum(moments, 0.0)
    model.body_iquat[body] = quat
