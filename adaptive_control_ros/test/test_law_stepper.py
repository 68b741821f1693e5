"""The controller node's step (laws/stepping.py): a step whose effort is not finite gives no
command and leaves the law exactly as it was before the step, so the next step equals that of
a twin law that never saw the failed one."""
from __future__ import annotations

import numpy as np
import pytest

from adaptive_control_ros.build import LAWS, build_law
from adaptive_control_ros.laws.stepping import PARTS, LawStepper

BIG = np.full(2, 1e308)  # finite inputs whose errors overflow: s, e2, z = +-inf, the effort too


def values_of(law) -> dict:
    """Every array (copied) and plain value of the law and of its filter and gain matrix."""
    parts = [("law", law)] + [(name, getattr(law, name)) for name in PARTS
                              if getattr(law, name, None) is not None]
    out = {}
    for label, part in parts:
        for key, value in vars(part).items():
            if isinstance(value, np.ndarray):
                out[f"{label}.{key}"] = value.copy()
            elif isinstance(value, (bool, int, float, str, type(None))):
                out[f"{label}.{key}"] = value
    return out


def assert_same(actual: dict, expected: dict) -> None:
    assert actual.keys() == expected.keys()
    for key, value in expected.items():
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(actual[key], value, err_msg=key)
        else:
            assert actual[key] == value, key


def twin_laws(name):
    values = {"controller": name, "model": "tr_robot"}
    if "limit_action" in LAWS[name][1].__dataclass_fields__:
        values["limit_action"] = "clamp"
    return build_law(dict(values)), build_law(dict(values))


def step_along(stepper, k, applied):
    t = k * 1e-3
    q = np.array([0.1 * np.sin(t), 0.05 * t])
    return stepper(q, np.array([0.1 * np.cos(t), 0.05]), q + 0.01, np.zeros(2), np.zeros(2),
                   applied)


@pytest.mark.parametrize("name", list(LAWS))
def test_a_non_finite_effort_leaves_the_law_as_before_the_step(name):
    law, twin = twin_laws(name)
    stepper, twin_stepper = LawStepper(law), LawStepper(twin)
    applied = np.array([1.0, -2.0]) if law.has_estimator else None
    for k in range(20):
        step_along(stepper, k, applied)
        step_along(twin_stepper, k, applied)
    before = values_of(law)
    assert stepper(np.array([0.2, 0.1]), np.array([0.1, 0.1]), -BIG, BIG, BIG, applied) is None
    assert stepper.failed == 1 and stepper.steps == 20
    assert stepper.last_failure.startswith("the law gave [") and \
        ("nan" in stepper.last_failure or "inf" in stepper.last_failure), stepper.last_failure
    assert_same(values_of(law), before)
    for k in range(20, 25):  # and on from there exactly as the twin
        u = step_along(stepper, k, applied)
        np.testing.assert_array_equal(u, step_along(twin_stepper, k, applied))
    assert_same(values_of(law), values_of(twin))


def test_new_gains_applied_before_a_failed_step_are_kept():
    """The node accepted the set: the failed step takes the law back to before its compute,
    with the new gains in place."""
    law, _ = twin_laws("pid")
    stepper = LawStepper(law)
    step_along(stepper, 0, None)
    new = type(law.gains)(**{**vars(law.gains), "Kp": (30.0,)})
    stepper.pending = lambda target: target.set_gains(new)
    assert stepper(np.array([0.2, 0.1]), np.array([0.1, 0.1]), -BIG, BIG, BIG, None) is None
    assert law.gains is new
    np.testing.assert_array_equal(law._Kp, [30.0, 30.0])
    assert np.all(np.isfinite(law.integral)) and np.all(np.isfinite(law.effort))
