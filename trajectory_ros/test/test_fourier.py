"""The Fourier excitation path: Swevers' series and its exact derivatives, rest at both ends,
the limits read from the robot description (a URDF parsed here with ElementTree, an MJCF with
a range) and met with the margin, reproducible draws, given coefficients and refusals."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from msgs_schema.robot_descriptions import describe, model_path
from trajectory_ros import fourier
from trajectory_ros.generators import Schedule, make_trajectory

H = 1e-5  # finite-difference step (s)
PANDA_ACCELERATION = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]  # Franka datasheet (rad/s^2)


def dense(g, points=200_001):
    """(t, q, q', q'') on a dense grid over the whole path."""
    t = np.linspace(0.0, g.duration, points)
    q, dq, ddq = (np.array(v).T for v in zip(*(g(ti) for ti in t)))
    return t, q, dq, ddq


def test_the_series_is_swevers_form_with_its_derivatives():
    """a = [1, -1], b = 0, w_f = 1: q = q0 + sin t - sin(2t) / 2, q' = cos t - cos 2t,
    q'' = -sin t + 2 sin 2t (at rest at t = 0)."""
    g = make_trajectory("fourier", "arm3", harmonics=2, base_frequency=1.0, center=[0.1, 0.2, 0.3],
                        coefficients=[1, -1, 0, 0] * 3, velocity_limit=5.0, acceleration_limit=5.0)
    assert g.period == 2 * math.pi and g.duration == 2 * math.pi
    for t in (0.3, 1.7, 5.9):
        expected = np.array([0.1, 0.2, 0.3]) + math.sin(t) - math.sin(2 * t) / 2
        np.testing.assert_allclose(g(t)[0], expected, rtol=0, atol=1e-15)
        np.testing.assert_allclose(g(t)[1], math.cos(t) - math.cos(2 * t), rtol=0, atol=1e-15)
        np.testing.assert_allclose(g(t)[2], -math.sin(t) + 2 * math.sin(2 * t), rtol=0, atol=1e-14)


@pytest.mark.parametrize("model,data", [("arm3", {}), ("ur5", {}), ("panda", {"periods": 2})])
def test_derivatives_match_central_differences(model, data):
    g = make_trajectory("fourier", model, **data)
    t = np.linspace(2 * H, g.duration - 2 * H, 1501)
    for order in (1, 2):
        analytic = np.array([g(ti)[order] for ti in t])
        fd = np.array([(g(ti + H)[order - 1] - g(ti - H)[order - 1]) / (2 * H) for ti in t])
        scale = np.abs(analytic).max(axis=0)
        assert np.all(np.abs(fd - analytic) <= 1e-7 * scale), np.abs(fd - analytic).max(0) / scale
    # every derivative order of fourier.derivative against a difference of the one below
    for order in (1, 2, 3, 4):
        ahead, behind = (fourier.derivative(np.array([2.1 + s]), g.a, g.b, g.base_frequency,
                                            order - 1) for s in (H, -H))
        exact = fourier.derivative(np.array([2.1]), g.a, g.b, g.base_frequency, order)
        np.testing.assert_allclose((ahead - behind) / (2 * H), exact, rtol=1e-7,
                                   atol=1e-7 * np.abs(exact).max())


@pytest.mark.parametrize("model", ["arm3", "ur5", "panda"])
def test_starts_and_ends_at_rest_at_the_center(model):
    g = make_trajectory("fourier", model, periods=2)
    center = np.array(g.center)
    for t in (-1.0, 0.0, g.duration, g.duration + 3.0):
        q, dq, ddq = g(t)
        np.testing.assert_allclose(q, center, rtol=0, atol=1e-14)
        assert not dq.any() and not ddq.any()
    for t in (1e-9, g.period, g.duration - 1e-9):  # continuous into the holds, at rest between
        q, dq, ddq = g(t)
        np.testing.assert_allclose(q, center, rtol=0, atol=1e-9)
        assert np.abs(dq).max() < 1e-8 and np.abs(ddq).max() < 1e-8


@pytest.mark.parametrize("model,data", [
    ("arm3", {}),
    ("arm3", {"margin": 0.5, "acceleration_limit": 1.0, "seed": 3}),
    ("ur5", {"acceleration_limit": 5.0}),
    ("panda", {"acceleration_limit": PANDA_ACCELERATION}),
])
def test_inside_the_limits_with_the_margin_and_at_the_tightest(model, data):
    """On a dense grid no joint leaves the middle margin of its range nor exceeds margin times
    its velocity and acceleration limits, each joint meets one of the three (the path is as
    large as they let it be), and ``usage`` is what the grid shows."""
    g = make_trajectory("fourier", model, **data)
    m = g.margin
    _, q, dq, ddq = dense(g)
    mid, half = (g.upper + g.lower) / 2, (g.upper - g.lower) / 2
    shares = {"position": np.abs(q - mid[:, None]).max(1) / half,
              "velocity": np.abs(dq).max(1) / g.velocity_limit,
              "acceleration": np.abs(ddq).max(1) / g.acceleration_limit}
    for key, share in shares.items():
        assert np.all(share <= m * (1 + 1e-12)), (key, share)
        # the exact extremes are at least what the grid finds, and no more than 1e-6 above
        assert np.all(g.usage[key] >= share - 1e-15) and np.all(g.usage[key] - share < 1e-6), key
    tightest = np.max([g.usage[k] for k in shares], axis=0)
    np.testing.assert_allclose(tightest, m, rtol=1e-12)
    print(model, data, {k: np.round(v, 3).tolist() for k, v in g.usage.items()})


def test_limits_come_from_the_description():
    """URDF <limit lower upper velocity> (read here with ElementTree) for UR5 and Panda's arm
    joints (the fingers locked); an MJCF hinge's range; where none: [-pi, pi], 2 rad/s."""
    for model in ("ur5", "panda"):
        description = describe(model)
        root = ET.parse(description.path).getroot()
        joints = {j.get("name"): j.find("limit") for j in root.iter("joint")
                  if j.get("type") in ("revolute", "prismatic")
                  and j.get("name") not in description.locked}
        g = make_trajectory("fourier", model)
        assert g.joint_names == list(joints)
        for key, got in (("lower", g.lower), ("upper", g.upper), ("velocity", g.velocity_limit)):
            np.testing.assert_array_equal(got, [float(limit.get(key)) for limit in joints.values()])
        np.testing.assert_array_equal(g.center, (g.lower + g.upper) / 2)
        assert np.all(g.acceleration_limit == 10.0)
    g = make_trajectory("fourier", "arm3")
    np.testing.assert_array_equal(np.r_[g.lower, g.upper, g.velocity_limit],
                                  [-math.pi] * 3 + [math.pi] * 3 + [2.0] * 3)


def test_an_mjcf_range_bounds_the_path(tmp_path):
    joint = '<joint name="q3" type="hinge" axis="0 1 0"'
    text = model_path("arm3").read_text().replace(joint, joint + ' range="0.5 1.5"')
    path = tmp_path / "arm3_ranged.xml"
    path.write_text(text)
    g = make_trajectory("fourier", str(path))
    assert (g.lower[2], g.upper[2], g.center[2]) == (0.5, 1.5, 1.0)
    _, q, _, _ = dense(g, 20_001)
    assert 0.55 - 1e-12 <= q[2].min() and q[2].max() <= 1.45 + 1e-12
    assert abs(g.usage["position"][2] - 0.9) < 1e-12  # the narrow range binds this joint


def test_draws_are_reproducible_and_given_coefficients_are_kept():
    g, again, other = (make_trajectory("fourier", "ur5", seed=s) for s in (4, 4, 5))
    np.testing.assert_array_equal(np.r_[g.a, g.b], np.r_[again.a, again.b])
    assert np.abs(g.a - other.a).max() > 0.01
    given = np.concatenate([g.a, g.b], axis=1).reshape(-1)  # a_i1..a_iN, b_i1..b_iN per joint
    explicit = make_trajectory("fourier", "ur5", coefficients=given.tolist())
    assert not explicit.drawn
    for t in (0.0, 1.234, 7.5):
        for value, ref in zip(explicit(t), g(t)):
            np.testing.assert_array_equal(value, ref)
    # the velocity at t = 0 for a path given off rest, and a path that exceeds the margin
    off_rest = given.copy()
    off_rest[0] += 0.1
    with pytest.raises(ValueError, match=r"joint 'shoulder_pan_joint' do not start at rest: "
                                         r"q'\(0\) = sum a = 0\.1"):
        make_trajectory("fourier", "ur5", coefficients=off_rest.tolist())
    # 1.3 times the path (about its centre, the range's middle) uses 1.3 times each share
    key = next(k for k in ("position", "velocity", "acceleration")
               if np.any(1.3 * g.usage[k] > 0.9))
    j = int(np.flatnonzero(1.3 * g.usage[key] > 0.9)[0])
    with pytest.raises(ValueError) as error:
        make_trajectory("fourier", "ur5", coefficients=(1.3 * given).tolist())
    assert str(error.value) == (
        f"the given coefficients take joint {g.joint_names[j]!r} to "
        f"{1.3 * g.usage[key][j]:.4g} of its {key} limit, beyond the margin 0.9")


@pytest.mark.parametrize("data,reason", [
    ({"harmonics": 1}, "harmonics must be an integer >= 2 (with one, a path at rest at its ends "
                        "does not move), got 1"),
    ({"harmonics": 2.5}, "harmonics must be an integer >= 2 (with one"),
    ({"periods": 0}, "periods must be an integer >= 1, got 0"),
    ({"seed": -1}, "seed must be an integer >= 0, got -1"),
    ({"base_frequency": 0.0}, "base_frequency must be finite and > 0"),
    ({"margin": 1.5}, "margin must be <= 1, got 1.5"),
    ({"velocity_limit": [2.0, 0.0, 2.0]}, "velocity_limit must be finite and > 0 on every joint"),
    ({"acceleration_limit": -1.0}, "acceleration_limit must be finite and > 0"),
    ({"position_lower": 1.0, "position_upper": -1.0}, "position range must be finite and > 0"),
    ({"center": [0.0, 3.0, 0.0]},
     "center 3 of joint 'q2' is outside the middle margin 0.9 of its range"),
    ({"coefficients": [0.1] * 7}, "coefficients: 7 values given, 2 N n = 30 expected"),
    ({"velocity_limit": [1.0, 2.0]}, "velocity_limit: 2 values given, 3 expected"),
    ({"amplitudes": [0.1]}, "fourier takes no amplitudes"),
])
def test_invalid_data_refused_with_reason(data, reason):
    with pytest.raises(ValueError) as error:
        make_trajectory("fourier", "arm3", **data)
    assert reason in str(error.value)


def test_into_and_the_schedule():
    """into writes the call with the chain rule to the bit; a change of the path is taken at
    rest (before the start: every drawn path starts at the centre) and refused mid-path."""
    g = make_trajectory("fourier", "panda")
    q, dq, ddq = (np.full(7, np.nan) for _ in range(3))
    for t, scale in ((0.0, 1.0), (3.3337, 0.5), (12.5, 2.0)):
        g.into(t, q, dq, ddq, scale)
        ref = g(t)
        np.testing.assert_array_equal(q, ref[0])
        np.testing.assert_array_equal(dq, ref[1] * scale)
        np.testing.assert_array_equal(ddq, ref[2] * (scale * scale))
    schedule = Schedule(g, start_time=1.0)
    other = make_trajectory("fourier", "panda", seed=7)
    assert schedule.replaced(other, 1.0, 1.0, 0.5).trajectory is other
    with pytest.raises(ValueError, match="refused"):
        schedule.replaced(other, 1.0, 1.0, 4.0)
