"""Parameter values without rclpy, shared by every package.

- ``per_joint``: one value or n values. A parameter such as ``kd``, ``joint_damping`` or
  ``inertia`` takes one value per joint, or one value for all of them; ``per_joint`` turns
  either into an array of n floats and refuses anything else with a ValueError that names the
  parameter.
- ``kind_of``: the ParameterSpec kind of a default value (what a gains field or a generator's
  datum is declared as).
"""
from __future__ import annotations

from typing import Any, Optional

import numpy as np


def per_joint(name: str, values: Any, n: Optional[int] = None, *, broadcast: bool = True,
              default: Optional[float] = None, allow_inf: bool = False) -> np.ndarray:
    """``values`` as a new float array of ``n`` elements.

    - one value is repeated n times (``broadcast=False``: exactly n values are needed);
    - ``n=None`` takes any number of values (the caller checks the length);
    - ``default`` (when given) fills n values where ``values`` is None or empty;
    - NaN is refused, and so is Inf unless ``allow_inf`` (then only +Inf: "no limit").
    """
    if default is not None and (values is None or np.size(values) == 0):
        return np.full(n, float(default))
    try:
        out = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {values!r} is not a number or a list of numbers") from None
    if n is not None and out.size != n:
        if broadcast and out.size == 1:
            out = np.full(n, out[0])
        else:
            either = " (or one for all)" if broadcast else ""
            raise ValueError(f"{name}: {out.size} values given, {n} expected{either}")
    bad = np.isnan(out) | (np.isinf(out) & ((out < 0) | (not allow_inf)))
    if np.any(bad):
        raise ValueError(f"{name}: {out.tolist()} holds NaN or "
                         f"{'-Inf' if allow_inf else 'Inf'}")
    return out


def kind_of(default: Any) -> str:
    """ParameterSpec kind of a default: bool, integer, double, string or double_array."""
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "integer"
    if isinstance(default, float):
        return "double"
    if isinstance(default, str):
        return "string"
    return "double_array"
