"""Compiled kernels (numba ``@njit(cache=True)``) of the plant's step around MuJoCo's: the held
effort clipped and applied, the state saved for a restore, in one call over MjData's arrays
(cached on disk beside this file: a fresh clone compiles once, later processes load it)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def hold_effort(effort, lower, upper, clipped, gear, actuated, applied, ctrl, disturbance,
                qfrc_applied, qpos, qvel, act, saved_qpos, saved_qvel, saved_act):
    """clipped = clip(effort, lower, upper) into ctrl, applied[actuated] = gear clipped,
    qfrc_applied = disturbance, and (qpos, qvel, act) saved. Returns -1 when an effort is not
    finite (nothing written), else the number of clipped values."""
    for i in range(effort.shape[0]):
        if not np.isfinite(effort[i]):
            return -1
    count = 0
    for i in range(effort.shape[0]):
        u = min(max(effort[i], lower[i]), upper[i])
        count += u != effort[i]
        clipped[i] = u
        ctrl[i] = u
        applied[actuated[i]] = u * gear[i]
    qfrc_applied[:] = disturbance
    saved_qpos[:] = qpos
    saved_qvel[:] = qvel
    saved_act[:] = act
    return count


def warm_up() -> None:
    """Compile or load ``hold_effort`` on the plant's argument types."""
    f, i = np.zeros(1), np.zeros(1, np.int64)
    hold_effort(f, f, f, f, f, i, f, f, f, f, f, f, f, f, f, f)
