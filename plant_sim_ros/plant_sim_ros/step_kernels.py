"""Compiled kernels (numba ``@njit(cache=True)``) of the plant's step around MuJoCo's: the held
effort checked, clipped and applied, the state saved for a restore, in one call over MjData's
arrays (cached on disk beside this file: a fresh clone compiles once, later processes load it)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def hold_effort(effort, bounds, clipped, gear, actuated, applied, ctrl, qpos, qvel, act, saved):
    """clipped = clip(effort, bounds[0], bounds[1]) into ctrl, applied[actuated] = gear clipped,
    and saved = (qpos, qvel, act). Returns -1 when the effort has
    not one value per actuator or one is not finite (nothing written), else the number of
    clipped values."""
    if effort.shape[0] != clipped.shape[0]:
        return -1
    for i in range(effort.shape[0]):
        if not np.isfinite(effort[i]):
            return -1
    count = 0
    for i in range(effort.shape[0]):
        u = min(max(effort[i], bounds[0, i]), bounds[1, i])
        count += u != effort[i]
        clipped[i] = u
        ctrl[i] = u
        applied[actuated[i]] = u * gear[i]
    nq, nv = qpos.shape[0], qvel.shape[0]
    saved[:nq] = qpos
    saved[nq:nq + nv] = qvel
    saved[nq + nv:] = act
    return count


def warm_up() -> None:
    """Compile or load ``hold_effort`` on the plant's argument types."""
    f, i = np.zeros(1), np.zeros(1, np.int64)
    hold_effort(f, np.zeros((2, 1)), f, f, i, f, f, f, f, f, np.zeros(3))
