"""One contract for every law (laws/base.py): validate_gains returns a warning or None, gains is
a property, reset_gains on every law, the anti-windup on the law's own effort limits (no effort
echo), a step that fails leaves the law as it was; and the one per-joint helper."""
from __future__ import annotations

import numpy as np
import pytest

from adaptive_control_ros.build import LAWS, build_law
from adaptive_control_ros.laws.adaptive import CompositeGains, CompositeLaw
from adaptive_control_ros.laws.pid_family import PidGains, PidLaw
from adaptive_control_ros.laws.stepping import LawStepper
from adaptive_control_ros.model.robot_model import RobotModel
from msgs_schema.values import per_joint

DT = 1e-3


@pytest.fixture(scope="module")
def tr():
    return RobotModel("tr_robot")


@pytest.mark.parametrize("name", list(LAWS))
def test_every_law_has_the_same_interface(name, tr):
    law_type, gains_type = LAWS[name]
    gains = gains_type(limit_action="clamp") if "limit_action" in gains_type.__dataclass_fields__ \
        else gains_type()
    warning = law_type.validate_gains(gains, tr, DT)
    assert warning is None or isinstance(warning, str)
    law = law_type(tr, gains, DT)
    assert law.gains is gains and isinstance(type(law).gains, property)
    law.reset_gains()  # on every law (a no-op where nothing is tuned)
    n = tr.n
    zeros = np.zeros(n)
    applied = zeros if law.has_estimator else None  # only estimators read the applied effort
    u = law.compute(zeros, zeros, np.full(n, 0.1), zeros, zeros, applied)
    assert u.shape == (n,) and np.all(np.isfinite(u))


def test_pid_without_an_effort_echo_integrates_and_winds_up_only_past_its_limit(tr):
    """A constant error e = 0.1: the integral grows by e T per step with no effort given (a joint
    state without effort field); with an effort limit below the command it freezes from the
    step after the first clipped command, and the command is still sent as computed."""
    q_d, zeros = np.array([0.1, 0.1]), np.zeros(2)
    free = PidLaw(tr, PidGains(), DT)
    for _ in range(5):
        free.compute(zeros, zeros, q_d, zeros, zeros, None)
    np.testing.assert_allclose(free.integral, 5 * 0.1 * DT, rtol=1e-12)
    limited = PidLaw(tr, PidGains(), DT)
    limited.set_effort_limit([1e-3, 1e9])  # joint 0 saturates at once, joint 1 never
    u = limited.compute(zeros, zeros, q_d, zeros, zeros, None).copy()
    assert abs(u[0]) > 1e-3
    for _ in range(4):
        limited.compute(zeros, zeros, q_d, zeros, zeros, None)
    np.testing.assert_allclose(limited.integral, [0.1 * DT, 5 * 0.1 * DT], rtol=1e-12)
    with pytest.raises(ValueError, match="effort_limit"):
        limited.set_effort_limit([1.0, -1.0])


def test_a_failed_solve_leaves_the_law_as_before_the_step(tr):
    """Composite law a few steps along a path, then P corrupted so that the step's solves fail
    (S = mu/c I + W P W^T no longer positive definite, after PredictionUpdate has written a^):
    the step gives no effort, is counted with its reason, and a^, P, ||P|| and the filters'
    state equal their values before the call."""
    law = CompositeLaw(tr, CompositeGains(kd=(100.0,), a0=(0.1,)), DT)
    for k in range(20):
        t = k * DT
        q = np.array([np.sin(t), 0.1 * t])
        law.compute(q, np.array([np.cos(t), 0.1]), q + 0.01, np.zeros(2), np.zeros(2),
                    np.array([1.0, -2.0]))
    law.gain_matrix.P[:] = -1e12 * np.eye(law.regressor.p)
    filtered = np.empty(law.filter.state_shape)
    before = {"a": law._a.copy(), "P": law.gain_matrix.P.copy(), "filter": filtered,
              "started": law.filter.save(filtered), "norm": law.gain_matrix.norm}
    stepper = LawStepper(law)  # the controller node's step: no command, counted, the reason
    assert stepper(np.array([0.3, 0.2]), np.array([1.0, 0.1]), np.array([0.31, 0.21]),
                   np.zeros(2), np.zeros(2), np.array([1.0, -2.0])) is None
    assert stepper.failed == 1 and stepper.steps == 0
    assert stepper.last_failure.startswith("LinAlgError: ")
    np.testing.assert_array_equal(law._a, before["a"])
    np.testing.assert_array_equal(law.gain_matrix.P, before["P"])
    after = np.empty(law.filter.state_shape)
    assert law.filter.save(after) == before["started"] and law.gain_matrix.norm == before["norm"]
    np.testing.assert_array_equal(after, before["filter"])
    with pytest.raises(np.linalg.LinAlgError):  # the law itself raises, and again leaves it
        law.compute(np.array([0.3, 0.2]), np.array([1.0, 0.1]), np.array([0.31, 0.21]),
                    np.zeros(2), np.zeros(2), np.array([1.0, -2.0]))
    np.testing.assert_array_equal(law._a, before["a"])


def test_build_law_takes_the_effort_limit_default_from_the_model():
    law = build_law({"controller": "pid", "model": "arm3", "limit_action": "clamp"})
    np.testing.assert_array_equal(law.effort_limit, [1e9] * 3)  # arm3 declares no ctrlrange
    law = build_law({"controller": "pid", "model": "arm3", "limit_action": "clamp",
                     "effort_limit": [500.0]})
    np.testing.assert_array_equal(law.effort_limit, [500.0] * 3)


@pytest.mark.parametrize("values, n, kwargs, result", [
    (2.0, 3, {}, [2.0, 2.0, 2.0]),
    ([1.0, 2.0], 2, {}, [1.0, 2.0]),
    (None, 2, {"default": 0.5}, [0.5, 0.5]),
    ([], 2, {"default": 0.0}, [0.0, 0.0]),
    ([1.0, np.inf], 2, {"allow_inf": True}, [1.0, np.inf]),
    ([1.0, 2.0, 3.0], None, {"broadcast": False}, [1.0, 2.0, 3.0]),
])
def test_per_joint_accepts_one_value_or_n(values, n, kwargs, result):
    np.testing.assert_array_equal(per_joint("x", values, n, **kwargs), result)


@pytest.mark.parametrize("values, n, kwargs, reason", [
    ([1.0, 2.0], 3, {}, "x: 2 values given, 3 expected (or one for all)"),
    ([1.0], 2, {"broadcast": False}, "x: 1 values given, 2 expected"),
    ([1.0, np.nan], 2, {}, "holds NaN or Inf"),
    ([1.0, np.inf], 2, {}, "holds NaN or Inf"),
    ([1.0, -np.inf], 2, {"allow_inf": True}, "holds NaN or -Inf"),
    ("abc", 2, {}, "is not a number"),
])
def test_per_joint_refuses_with_the_name(values, n, kwargs, reason):
    with pytest.raises(ValueError, match=reason.replace("(", r"\(").replace(")", r"\)")):
        per_joint("x", values, n, **kwargs)
