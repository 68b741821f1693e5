"""The one conversion of the laws' joint efforts into actuator commands, which controller_node
and the in-process runner both send (``Transmission.command``).

A MuJoCo ``<motor joint="j" gear="g"/>`` applies the effort tau_j = g u along its joint for the
command u (the drive's own force or torque, what an effort-controlled drive is sent), so a law's
effort tau_j is commanded as

    u_i = tau_j / g_j,    j = joints[i],

g the gear or transmission ratio (1 where the model gives none). Commands go in the order of
``joints`` (controller_node's ``joints`` parameter, as JointGroupEffortController's: command i
drives joints[i]); the law's efforts are in its joints' order. A controller's model drives its
joints with one actuator each in joint order (``Transmission.of_model``), the order in which
plant_node takes its commands, so the default ``joints`` (the model's joints in model order)
is what the plant takes; the in-process runner commands the plant's actuators in their order.
"""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
from numba import njit


class Transmission:
    """Joint efforts (the law's joint order) -> commands (``joints`` order)."""

    def __init__(self, law_joints: Sequence[str], gear: Sequence[float],
                 joints: Optional[Sequence[str]] = None, label: str = "model"):
        """``law_joints``: the joints of the law's efforts, in their order; ``gear``: the gear
        of the actuator driving each of them; ``joints``: the joints commanded, in command
        order (default: ``law_joints``); ``label`` names the model in the errors. ValueError,
        with the reason, where a gear is 0 or ``joints`` is not ``law_joints`` in some order
        (``joints_error``)."""
        law_joints = list(law_joints)
        gear = np.asarray(gear, dtype=float)
        if gear.shape != (len(law_joints),) or np.any(gear == 0) or not np.all(np.isfinite(gear)):
            raise ValueError(f"{label}: the gear of joints {law_joints} is {gear.tolist()}: one "
                             "finite nonzero value per joint")
        self.joints = law_joints if joints is None else list(joints)
        reason = joints_error(self.joints, law_joints)
        if reason:
            raise ValueError(f"{label}: {reason}")
        self.order = np.array([law_joints.index(j) for j in self.joints], dtype=np.int64)
        """order[i]: the index in the law's efforts of the joint command i drives."""
        self.gear = gear[self.order]
        """The gear of each command's actuator, in command order."""
        self.out = np.zeros(len(law_joints))
        self.command(np.zeros(len(law_joints)))  # the kernel compiled or loaded now

    @classmethod
    def of_model(cls, mj_model, joint_names: Sequence[str],
                 joints: Optional[Sequence[str]] = None, label: str = "model") -> "Transmission":
        """The transmission of a controller's model: ``mj_model``'s actuators must drive its
        joints ``joint_names`` one each in joint order (ValueError with the reason otherwise)."""
        n = len(joint_names)
        driven = [int(mj_model.jnt_dofadr[j]) for j in mj_model.actuator_trnid[:, 0]]
        if driven != list(range(n)):
            raise ValueError(
                f"{label}: the laws drive every joint, one actuator each in joint order; its "
                f"actuators drive joints {driven} of {n} (an underactuated model such as "
                "xy_table_flexible is controlled through its rigid model xy_table)")
        return cls(joint_names, mj_model.actuator_gear[:, 0], joints, label)

    def command(self, effort: np.ndarray) -> np.ndarray:
        """The commands of the law's ``effort``, written into (and returned as) ``self.out``."""
        to_command(effort, self.order, self.gear, self.out)
        return self.out


def joints_error(joints: Sequence[str], model_joints: Sequence[str]) -> Optional[str]:
    """Why ``joints`` cannot be the joints a law on a model with ``model_joints`` drives (each
    of the model's joints once, in any order), or None."""
    unknown = [j for j in joints if j not in model_joints]
    if unknown:
        return f"joints {unknown} are not joints of the model (its joints: {list(model_joints)})"
    repeated = sorted({j for j in joints if list(joints).count(j) > 1})
    if repeated:
        return f"joints {repeated} are named more than once"
    missing = [j for j in model_joints if j not in joints]
    if missing:
        return (f"joints lack the model's joints {missing}: the law drives every joint of its "
                "model")
    return None


@njit(cache=True)
def to_command(effort, order, gear, out):
    """out[i] = effort[order[i]] / gear[i]."""
    for i in range(order.shape[0]):
        out[i] = effort[order[i]] / gear[i]
