"""Reference generators: analytic derivatives against finite differences, the Cartesian paths
against MuJoCo's forward kinematics of the same MJCF (an oracle independent of Pinocchio), the
seeds' circles, and refused data with their reasons."""
import math

import mujoco
import numpy as np
import pytest

from msgs_schema.robot_descriptions import model_path
from trajectory_ros.generators import Schedule, make_trajectory, quintic

H = 1e-5  # finite-difference step (s)


def kinks(g):
    """Instants where a derivative up to the third jumps (a central difference of width 2 H
    across them carries an O(H * jump) error that says nothing about the analytic values)."""
    if hasattr(g, "segment_time"):  # quintic segments: the jerk turns at every way-point
        return np.arange(g.segments + 1) * g.segment_time
    if hasattr(g, "ramp_time"):  # trapezoidal speed: the acceleration steps
        return np.array([0.0, g.ramp_time, g.duration - g.ramp_time, g.duration])
    if math.isfinite(g.duration) and g.duration > 0:  # min_jerk: the jerk starts and stops
        return np.array([0.0, g.duration])
    return np.array([])


CASES = [
    ("tr_circle", "tr_robot", {}, 2 * math.pi),
    ("tr_circle", "tr_robot", {"omega": 10.0, "center": [0.1, -0.2], "radius": 0.5}, 2 * math.pi / 10),
    ("xy_circle", "xy_table", {}, 1.0),
    ("xy_circle", "xy_table_flexible", {"omega": 0.5 * math.pi}, 4.0),
    ("arm_lines", "arm3", {}, 3.0),
    ("arm_lines", "arm3", {"closed": False, "segment_time": 0.4}, 2.0),
    ("arm_trapezoid_line", "arm3", {}, None),
    ("setpoint", "arm3", {}, 1.0),
    ("min_jerk", "tr_robot", {}, None),
    ("sines", "arm3", {}, 5.0),
    ("sines", "xy_table_flexible", {}, 5.0),
]


@pytest.mark.parametrize("name,model,data,horizon", CASES)
def test_derivatives_match_central_differences(name, model, data, horizon):
    g = make_trajectory(name, model, **data)
    end = g.duration if horizon is None else horizon
    t = np.linspace(-0.1, end + 0.1, 1501)
    k = kinks(g)
    if k.size:
        t = t[np.min(np.abs(t[:, None] - k[None]), axis=1) > 2 * H]
    now = [g(ti) for ti in t]
    before, after = [g(ti - H) for ti in t], [g(ti + H) for ti in t]
    for order in (1, 2):
        analytic = np.array([ref[order] for ref in now])
        fd = np.array([(a[order - 1] - b[order - 1]) / (2 * H) for a, b in zip(after, before)])
        scale = np.abs(analytic).max(axis=0)
        assert np.all(np.abs(fd - analytic) <= 1e-6 * scale + 1e-12), (order, np.abs(fd - analytic).max(0) / scale)
    assert len(g(0.0)[0]) == len(g.joint_names)


def test_quintic_lines_are_smooth_at_the_way_points():
    g = make_trajectory("arm_lines", "arm3")
    for t in np.arange(7) * g.segment_time:
        left, right = g(t - 1e-9), g(t + 1e-9)
        assert np.abs(right[1]).max() < 1e-6 and np.abs(left[2] - right[2]).max() < 1e-5


class ToolOracle:
    """MuJoCo's tool site position and Jacobian for the same MJCF."""

    def __init__(self):
        self.m = mujoco.MjModel.from_xml_path(str(model_path("arm3")))
        self.d = mujoco.MjData(self.m)
        self.site = self.m.site("tool").id
        self.jac = np.zeros((3, self.m.nv))

    def __call__(self, q, dq):
        self.d.qpos[:] = q
        mujoco.mj_forward(self.m, self.d)
        mujoco.mj_jacSite(self.m, self.d, self.jac, None, self.site)
        return self.d.site_xpos[self.site].copy(), self.jac @ dq


def distance_to_segment(x, a, b):
    u = (b - a) / np.linalg.norm(b - a)
    along = np.dot(x - a, u)
    assert -1e-12 <= along <= np.linalg.norm(b - a) + 1e-12
    return np.linalg.norm(x - a - along * u)


def test_arm_lines_follow_the_six_segments():
    g = make_trajectory("arm_lines", "arm3")
    oracle = ToolOracle()
    points = g.waypoints
    assert len(points) == 6 and g.segments == 6 and g.period == 3.0
    worst_fk, worst_line, worst_speed, peak = 0.0, 0.0, 0.0, np.zeros(3)
    for t in np.linspace(0.0, 2 * g.period, 3001):  # two passes of the hexagon
        q, dq, _ = g(t)
        x, v = oracle(q, dq)
        x_path, v_path, _ = g.tool_path(t % g.period)
        i = min(int((t % g.period) / g.segment_time), 5)
        worst_fk = max(worst_fk, np.linalg.norm(x - x_path))
        worst_line = max(worst_line, distance_to_segment(x, points[i], points[(i + 1) % 6]))
        worst_speed = max(worst_speed, np.linalg.norm(v - v_path))
        peak = np.maximum(peak, np.abs(dq))
    assert worst_fk < 1e-9 and worst_line < 1e-9 and worst_speed < 1e-9
    # Choi 2003: fast, joint speeds about 3 rad/s (measured 2.92, 2.72, 2.55 rad/s)
    assert 2.5 < peak.max() < 3.5
    np.testing.assert_allclose(g(0.0)[0], g(g.period)[0], atol=1e-12)


def test_trapezoid_line_peaks_at_1_5_m_per_s():
    g = make_trajectory("arm_trapezoid_line", "arm3")
    oracle = ToolOracle()
    a, b = g.waypoints
    t = np.linspace(0.0, g.duration, 2001)
    speed, worst_fk = [], 0.0
    for ti in t:
        q, dq, _ = g(ti)
        x, v = oracle(q, dq)
        worst_fk = max(worst_fk, np.linalg.norm(x - g.tool_path(ti)[0]), distance_to_segment(x, a, b))
        speed.append(np.linalg.norm(v))
    speed = np.array(speed)
    assert worst_fk < 1e-9
    assert abs(speed.max() - 1.5) < 1e-9
    cruise = (t > g.ramp_time) & (t < g.duration - g.ramp_time)
    assert np.abs(speed[cruise] - 1.5).max() < 1e-9
    ramp = t < g.ramp_time  # speed rises linearly at the acceleration
    np.testing.assert_allclose(speed[ramp], g.acceleration * t[ramp], atol=1e-9)
    x_end, _ = oracle(g(g.duration + 1.0)[0], np.zeros(3))
    assert np.linalg.norm(x_end - b) < 1e-9 and np.abs(g(g.duration + 1.0)[1]).max() == 0.0


def test_tr_circle_puts_the_payload_on_its_circle():
    m = mujoco.MjModel.from_xml_path(str(model_path("tr_robot")))
    d = mujoco.MjData(m)
    for data in ({}, {"radius": 0.2, "center": [0.3, -0.4], "omega": 10.0}):
        g = make_trajectory("tr_circle", "tr_robot", **data)
        r, (xm, ym), w = g.radius, g.center, g.omega
        worst = 0.0
        for t in np.linspace(0.0, 10.0, 2001):
            d.qpos[:] = g(t)[0]
            mujoco.mj_kinematics(m, d)
            payload = d.body("payload").xpos[:2]
            worst = max(worst, np.linalg.norm(payload - [xm + r * math.cos(w * t), ym + r * math.sin(w * t)]))
        assert worst < 1e-12
    # The plant's initial state x = r - l sqrt(3)/2, phi = pi/6 is the circle's start point.
    q0 = make_trajectory("tr_circle", "tr_robot")(0.0)[0]
    np.testing.assert_allclose(q0, [0.3 - 0.75 * math.sqrt(3) / 2, math.pi / 6], atol=1e-15)


def test_xy_circle_in_belt_wheel_angles():
    g = make_trajectory("xy_circle", "xy_table")
    for t in np.linspace(0, 1, 11):
        phi1, phi3 = g(t)[0]
        np.testing.assert_allclose(
            [0.01 * phi1, 0.01 * phi3],
            [0.5 - 0.25 * math.cos(2 * math.pi * t), 0.5 + 0.25 * math.sin(2 * math.pi * t)],
            atol=1e-14,
        )
    # report appendix E: ideal initial state phi1 = 25, phi3 = 50 rad, phi3' = 50 pi rad/s
    q0, dq0, _ = g(0.0)
    np.testing.assert_allclose(np.r_[q0, dq0], [25, 50, 0, 50 * math.pi], atol=1e-12)
    flexible = make_trajectory("xy_circle", "xy_table_flexible")
    assert flexible.joint_names == ["phi1", "phi2", "phi3"]
    for ref_rigid, ref_flex in zip(g(0.3), flexible(0.3)):
        np.testing.assert_array_equal(ref_flex, ref_rigid[[0, 0, 1]])


def test_setpoint_min_jerk_and_sines():
    q, dq, ddq = make_trajectory("setpoint", "arm3")(3.0)
    np.testing.assert_array_equal(q, [math.pi / 10] * 3)
    assert not dq.any() and not ddq.any()
    g = make_trajectory("min_jerk", "arm3", start=[0, 0, 0], goal=[1, -1, 0.5], duration=2.0)
    np.testing.assert_allclose(g(1.0)[0], [0.5, -0.5, 0.25], atol=1e-15)
    np.testing.assert_allclose(g(1.0)[1], [15 / 16, -15 / 16, 15 / 32], atol=1e-15)
    np.testing.assert_array_equal(g(-1.0)[0], [0, 0, 0])
    np.testing.assert_array_equal(g(5.0)[0], [1, -1, 0.5])
    assert not g(5.0)[1].any() and not g(-1.0)[2].any()
    assert quintic(1.0) == (1.0, 0.0, 0.0)
    s = make_trajectory("sines", "tr_robot", offset=[0.1, 0.2], amplitudes=[1, 2, 3, 4],
                        frequencies=[1, 0.5, 0.25, 2])
    t = 0.3
    expected = [0.1 + math.sin(2 * math.pi * t) + 2 * math.sin(math.pi * t),
                0.2 + 3 * math.sin(0.5 * math.pi * t) + 4 * math.sin(4 * math.pi * t)]
    np.testing.assert_allclose(s(t)[0], expected, atol=1e-15)


@pytest.mark.parametrize("name,model,data,reason", [
    ("tr_circle", "tr_robot", {"radius": 0.4}, "|yM| + r = 0.775 m must stay below l = 0.75 m"),
    ("tr_circle", "tr_robot", {"radius": 0.1, "center": [0.0, -0.7]}, "out of the pendulum's reach"),
    ("tr_circle", "tr_robot", {"radius": -0.1}, "radius must be finite and >= 0"),
    ("tr_circle", "tr_robot", {"omega": -1.0}, "omega must be finite and >= 0"),
    ("tr_circle", "arm3", {}, "model 'arm3' has no joint 'phi' carrying a body 'payload'"),
    ("xy_circle", "xy_table", {"radius": -0.25}, "radius must be finite and >= 0"),
    ("xy_circle", "xy_table", {"wheel_radius": [0.01, 0.0]}, "wheel_radius must be > 0"),
    ("xy_circle", "tr_robot", {}, "xy_circle needs the joints phi1, phi3"),
    ("arm_lines", "arm3", {"waypoints": [0.6, 0, 0.3, 1.5, 0, 0.4]}, "way-point 1 [1.5, 0.0, 0.4] is out of reach"),
    ("arm_lines", "arm3", {"waypoints": [0.6, 0, 0.3, 0.0, 0.0, 0.8]}, "passes near a singularity"),
    ("arm_lines", "arm3", {"waypoints": [0.6, 0, 0.3, 0.999, 0, 0.4]}, "passes near a singularity"),
    ("arm_lines", "arm3", {"waypoints": [0.3, -0.3, 0.6, -0.3, 0.3, 0.6], "closed": False},
     "segment 0 (way-point 0 -> 1) passes near a singularity"),
    ("arm_lines", "arm3", {"waypoints": [0.6, 0, 0.3, 0.5]}, "need 3 (x, y, z) per way-point"),
    ("arm_lines", "arm3", {"segment_time": 0.0}, "segment_time must be finite and > 0"),
    ("arm_lines", "arm3", {"radius": 0.3}, "arm_lines takes no radius"),
    ("arm_trapezoid_line", "arm3", {"peak_speed": -1.5}, "peak_speed must be finite and > 0"),
    ("arm_trapezoid_line", "arm3", {"waypoints": [0.6, -0.1, 0.3, 0.6, 0.1, 0.3]},
     "line of 0.2 m too short to reach peak_speed 1.5 m/s"),
    ("arm_trapezoid_line", "arm3", {"waypoints": [0.6, 0, 0.3, 0.5, 0, 0.3, 0.4, 0, 0.3]},
     "3 way-points given, 2 expected"),
    ("arm_trapezoid_line", "tr_robot", {}, "model 'tr_robot' has no frame (MJCF site or body) named 'tool'"),
    ("arm_trapezoid_line", "tr_robot", {"tool_frame": "payload"}, "has 2 joints: a Cartesian tool path needs exactly 3"),
    ("setpoint", "arm3", {"setpoint": [0.1, 0.2]}, "setpoint: 2 values given, 3 expected"),
    ("setpoint", "arm3", {"setpoint": [0.1, float("nan"), 0.2]}, "holds NaN or Inf"),
    ("min_jerk", "arm3", {"duration": -2.0}, "duration must be finite and > 0"),
    ("sines", "arm3", {"amplitudes": [0.1] * 4}, "amplitudes: 4 values, need K > 0 per joint"),
    ("sines", "arm3", {"frequencies": [-1.0] * 9}, "frequencies must be >= 0"),
    ("spiral", "arm3", {}, "unknown trajectory 'spiral'"),
])
def test_invalid_data_refused_with_reason(name, model, data, reason):
    with pytest.raises(ValueError) as error:
        make_trajectory(name, model, **data)
    assert reason in str(error.value)


def test_schedule_start_time_and_time_scale():
    g = make_trajectory("tr_circle", "tr_robot")
    s = Schedule(g, start_time=1.0, time_scale=0.5)
    q, dq, ddq = s(0.4)  # before start_time: the start point, at rest
    np.testing.assert_array_equal(q, g(0.0)[0])
    assert not dq.any() and not ddq.any()
    for stamp in (1.5, 3.0, 7.25):
        q, dq, ddq = s(stamp)
        ref = g(0.5 * (stamp - 1.0))
        np.testing.assert_array_equal(q, ref[0])
        np.testing.assert_allclose(dq, 0.5 * ref[1], rtol=1e-15)
        np.testing.assert_allclose(ddq, 0.25 * ref[2], rtol=1e-15)
    with pytest.raises(ValueError, match="time_scale must be finite and >= 0"):
        Schedule(g, time_scale=-1.0)


@pytest.mark.parametrize("name, model", [("tr_circle", "tr_robot"), ("xy_circle", "xy_table_flexible"),
                                         ("sines", "arm3"), ("arm_lines", "arm3")])
def test_into_writes_the_call_with_the_chain_rule(name, model):
    """into(t, q, dq, ddq, c) writes (q_d, c q_d', c^2 q_d'') of the call at t, to the bit."""
    g = make_trajectory(name, model)
    n = len(g.joint_names)
    q, dq, ddq = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    for t, scale in ((0.0, 1.0), (0.3337, 0.5), (1.25, 2.0)):
        g.into(t, q, dq, ddq, scale)
        ref = g(t)
        np.testing.assert_array_equal(q, ref[0])
        np.testing.assert_array_equal(dq, ref[1] * scale)
        np.testing.assert_array_equal(ddq, ref[2] * (scale * scale))
    s = Schedule(g, start_time=0.5, time_scale=0.5)
    for stamp in (0.2, 0.5, 1.7):
        s.into(stamp, q, dq, ddq)
        for written, called in zip((q, dq, ddq), s(stamp)):
            np.testing.assert_array_equal(written, called)


def test_cartesian_path_on_and_off_its_grid_is_the_newton_solution():
    """At a grid time the call returns the grid's point, off it the solve from the Taylor
    guess: both what Newton gives from the grid's point, to 1e-12 rad (to the bit on it)."""
    g = make_trajectory("arm_lines", "arm3")
    for t in (0.0, 0.123, 0.4999, 1.0, 0.1234567, 2.9995):
        k = int(round(t / g._grid_dt))
        solved = g.kinematics.joint_motion(*g.tool_path(t), g._grid[k, 0])
        for value, ref in zip(g(t), solved):
            if t == g._grid_times[k]:
                np.testing.assert_array_equal(value, ref)
            else:
                np.testing.assert_allclose(value, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))


def test_schedule_rephases_speed_changes_and_refuses_jumps():
    old = Schedule(make_trajectory("tr_circle", "tr_robot"))
    stamp = 2.0
    q_before = old(stamp)[0]
    # a new omega: the phase w t is kept, so the position goes on without a jump
    faster = old.replaced(make_trajectory("tr_circle", "tr_robot", omega=3.0), 0.0, 1.0, stamp)
    np.testing.assert_allclose(faster(stamp)[0], q_before, atol=1e-12)
    np.testing.assert_allclose(faster(stamp)[1], 3.0 * old(stamp)[1], rtol=1e-12)
    # a new time scale or start time: the generator time is kept
    slower = old.replaced(old.trajectory, 0.5, 0.25, stamp)
    np.testing.assert_allclose(slower(stamp)[0], q_before, atol=1e-12)
    np.testing.assert_allclose(slower(stamp + 1.0)[0], old.trajectory(2.25)[0], atol=1e-12)
    # a new radius moves the payload now: refused, with the jump it would make
    with pytest.raises(ValueError, match=r"q_d of joint '.+' jump by 0\.\d+ at t = 2\.000000 s"):
        old.replaced(make_trajectory("tr_circle", "tr_robot", radius=0.2), 0.0, 1.0, stamp)
    np.testing.assert_array_equal(old(stamp)[0], q_before)
    # the Cartesian hexagon re-phased to a shorter segment time, mid-segment
    lines = Schedule(make_trajectory("arm_lines", "arm3"))
    quick = lines.replaced(make_trajectory("arm_lines", "arm3", segment_time=0.4), 0.0, 1.0, 1.3)
    np.testing.assert_allclose(quick(1.3)[0], lines(1.3)[0], atol=1e-12)
    # nothing published yet: any change goes and the clock starts from zero
    fresh = old.replaced(make_trajectory("tr_circle", "tr_robot", radius=0.2), 0.0, 1.0, None)
    np.testing.assert_array_equal(fresh(0.0)[0], fresh.trajectory(0.0)[0])
