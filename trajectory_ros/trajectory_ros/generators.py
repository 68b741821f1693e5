"""Reference trajectories of the seeds with analytic derivatives (plain Python, no rclpy).

A generator is called with a time t (s) and returns new arrays (q_d, q_d', q_d''), one entry per
joint of its model in the model's joint order (``joint_names``); ``into(t, q, dq, ddq,
time_scale)`` writes the same values, the derivatives scaled by ``time_scale`` and its square,
into given arrays (a loop's preallocated rows: the compiled generators then allocate nothing).
``duration`` is the time after which the reference stays constant (``inf`` for periodic or
endless ones); before t = 0 and after ``duration`` a finite generator holds its end point at
rest. Generators whose motion depends on time only through ``rate * t`` (the rest of their data
fixed) give that ``rate``: ``Schedule`` uses it to re-phase a change of speed without a jump.

``make_trajectory(name, model, **data)`` builds one by name from plain keyword data; invalid data
raise ValueError with the reason.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, Optional

import numpy as np
from numba import njit

from msgs_schema.values import per_joint

from . import fourier
from .kinematics import ToolKinematics, joint_limits, joint_names, link_length

Reference = tuple[np.ndarray, np.ndarray, np.ndarray]


def _nonnegative(name: str, value: Any) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


def _positive(name: str, value: Any) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def quintic(tau: float) -> tuple[float, float, float]:
    """Rest-to-rest quintic s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] and its derivatives."""
    t2 = tau * tau
    return (
        t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
        30.0 * t2 * (1.0 + tau * (-2.0 + tau)),
        60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)),
    )


class Trajectory(ABC):
    """The generator interface: ``__call__``, ``joint_names``, ``duration``, ``rate``."""

    PARAMETERS: dict[str, str] = {}
    """Data keys with their meaning, units and admissible range (the node's parameters)."""
    joint_names: list[str]
    duration: float = math.inf
    rate: Optional[float] = None

    @classmethod
    @abstractmethod
    def default_data(cls, model: str | Path) -> dict:
        """The data a generator for ``model`` takes where none is given."""

    @classmethod
    @abstractmethod
    def from_model(cls, model: str | Path, **data) -> "Trajectory":
        """The generator for ``model`` (name, MJCF or URDF path) with ``data``."""

    @abstractmethod
    def __call__(self, t: float) -> Reference:
        """(q_d, q_d', q_d'') at time ``t`` (s), new arrays."""

    def into(self, t: float, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
             time_scale: float = 1.0) -> None:
        """q = q_d(t), dq = time_scale q_d'(t), ddq = time_scale^2 q_d''(t), written into the
        given arrays (the chain rule of a generator run at ``time_scale``)."""
        position, velocity, acceleration = self(t)
        q[:] = position
        np.multiply(velocity, time_scale, out=dq)
        np.multiply(acceleration, time_scale * time_scale, out=ddq)


class TRCircle(Trajectory):
    """TR-robot payload on a circle (report eq. 3.5-3.10): payload at (x + l cos phi, l sin phi),
    phi_d = asin((yM + r sin wt) / l), x_d = xM + r cos wt - l cos phi_d. Joints [x, phi]."""

    PARAMETERS = {
        "radius": "circle radius r (m), >= 0, |yM| + r < l",
        "center": "circle centre [xM, yM] (m)",
        "omega": "angular speed w of the payload on the circle (rad/s), >= 0",
    }

    def __init__(self, joint_names: list[str], length: float, radius: float, center, omega: float):
        self.joint_names = list(joint_names)
        if self.joint_names != ["x", "phi"]:
            raise ValueError(f"tr_circle needs the joints [x, phi], the model has {self.joint_names}")
        self.length = _positive("pendulum length l", length)
        self.radius = _nonnegative("radius", radius)
        self.center = per_joint("center", center, 2, broadcast=False)
        self.omega = _nonnegative("omega", omega)
        reach = abs(self.center[1]) + self.radius
        if reach >= self.length:
            raise ValueError(
                f"circle out of the pendulum's reach: |yM| + r = {reach:g} m must stay below "
                f"l = {self.length:g} m"
            )
        self.rate = self.omega
        self._xm, self._ym = float(self.center[0]), float(self.center[1])
        self(0.0)  # its compiled kernel loaded (or compiled) now, not at the first call

    @classmethod
    def default_data(cls, model):
        return {"radius": 0.3, "center": [0.0, 0.375], "omega": 1.0}

    @classmethod
    def from_model(cls, model, **data):
        return cls(joint_names(model), link_length(model, "phi", "payload"), **data)

    def __call__(self, t: float) -> Reference:
        q, dq, ddq = np.empty(2), np.empty(2), np.empty(2)
        self.into(t, q, dq, ddq)
        return q, dq, ddq

    def into(self, t, q, dq, ddq, time_scale=1.0) -> None:
        tr_circle(t, self.radius, self.omega, self.length, self._xm, self._ym, time_scale, q, dq, ddq)


@njit(cache=True)
def tr_circle(t, r, w, l, xm, ym, time_scale, q, dq, ddq):
    """(q_d, time_scale q_d', time_scale^2 q_d'') of TRCircle at t into q, dq, ddq."""
    c, s = math.cos(w * t), math.sin(w * t)
    # l sin(phi) = yM + r sin(wt) and its time derivatives
    h, dh, ddh = ym + r * s, r * w * c, -r * w * w * s
    sin_p = h / l
    cos_p = math.sqrt(1.0 - sin_p * sin_p)
    phi = math.asin(sin_p)
    dphi = dh / (l * cos_p)
    ddphi = (ddh + l * sin_p * dphi * dphi) / (l * cos_p)
    scale2 = time_scale * time_scale
    q[0], q[1] = xm + r * c - l * cos_p, phi
    dq[0], dq[1] = (-r * w * s + l * sin_p * dphi) * time_scale, dphi * time_scale
    ddq[0] = (-r * w * w * c + l * cos_p * dphi * dphi + l * sin_p * ddphi) * scale2
    ddq[1] = ddphi * scale2


class XYCircle(Trajectory):
    """XY-table circle (report eq. 4.10-4.11): x_d = xc - r cos wt, y_d = yc + r sin wt, as
    belt-wheel angles phi1 = x / rx, phi3 = y / ry; on the flexible table phi2 follows phi1."""

    PARAMETERS = {
        "radius": "circle radius r (m), >= 0",
        "center": "circle centre [xc, yc] (m)",
        "omega": "angular speed w on the circle (rad/s), >= 0",
        "wheel_radius": "belt-wheel radii [rx, ry] (m), > 0",
    }
    _AXIS = {"phi1": 0, "phi2": 0, "phi3": 1}

    def __init__(self, joint_names: list[str], radius: float, center, omega: float, wheel_radius):
        self.joint_names = list(joint_names)
        if not {"phi1", "phi3"} <= set(self.joint_names) <= set(self._AXIS):
            raise ValueError(
                f"xy_circle needs the joints phi1, phi3 (and optionally phi2), the model has "
                f"{self.joint_names}"
            )
        self.radius = _nonnegative("radius", radius)
        self.center = per_joint("center", center, 2, broadcast=False)
        self.omega = _nonnegative("omega", omega)
        self.wheel_radius = per_joint("wheel_radius", wheel_radius, 2, broadcast=False)
        if np.any(self.wheel_radius <= 0):
            raise ValueError(f"wheel_radius must be > 0, got {self.wheel_radius.tolist()}")
        self._axis = np.array([self._AXIS[name] for name in self.joint_names], dtype=np.int64)
        self._scale = 1.0 / self.wheel_radius[self._axis]
        self._xc, self._yc = float(self.center[0]), float(self.center[1])
        self.rate = self.omega
        self(0.0)  # its compiled kernel loaded (or compiled) now, not at the first call

    @classmethod
    def default_data(cls, model):
        return {"radius": 0.25, "center": [0.5, 0.5], "omega": 2 * math.pi,
                "wheel_radius": [0.01, 0.01]}

    @classmethod
    def from_model(cls, model, **data):
        return cls(joint_names(model), **data)

    def __call__(self, t: float) -> Reference:
        n = len(self.joint_names)
        q, dq, ddq = np.empty(n), np.empty(n), np.empty(n)
        self.into(t, q, dq, ddq)
        return q, dq, ddq

    def into(self, t, q, dq, ddq, time_scale=1.0) -> None:
        xy_circle(t, self.radius, self.omega, self._xc, self._yc, self._axis, self._scale,
                  time_scale, q, dq, ddq)


@njit(cache=True)
def xy_circle(t, r, w, xc, yc, axis, scale, time_scale, q, dq, ddq):
    """(q_d, time_scale q_d', time_scale^2 q_d'') of XYCircle at t into q, dq, ddq: the table's
    (x, y) motion on each joint's axis (0: x, 1: y), scaled by 1 / wheel radius."""
    c, s = math.cos(w * t), math.sin(w * t)
    scale2 = time_scale * time_scale
    for i in range(axis.shape[0]):
        if axis[i] == 0:
            x, dx, ddx = xc - r * c, r * w * s, r * w * w * c
        else:
            x, dx, ddx = yc + r * s, r * w * c, -r * w * w * s
        q[i] = x * scale[i]
        dq[i] = dx * scale[i] * time_scale
        ddq[i] = ddx * scale[i] * scale2


class Setpoint(Trajectory):
    """Constant q_d (Nicosia-Tomei 1993, Theorem 2: q_d = [pi/10, pi/10, pi/10])."""

    PARAMETERS = {"setpoint": "q_d, one value per joint (rad or m)"}
    duration = 0.0

    def __init__(self, joint_names: list[str], setpoint):
        self.joint_names = list(joint_names)
        self.setpoint = per_joint("setpoint", setpoint, len(self.joint_names), broadcast=False)
        self._zero = np.zeros(len(self.joint_names))

    @classmethod
    def default_data(cls, model):
        return {"setpoint": [math.pi / 10] * len(joint_names(model))}

    @classmethod
    def from_model(cls, model, **data):
        return cls(joint_names(model), **data)

    def __call__(self, t: float) -> Reference:
        return self.setpoint.copy(), self._zero.copy(), self._zero.copy()


class MinJerk(Trajectory):
    """Point-to-point minimum-jerk motion q = q0 + (q1 - q0) s(t / T), s the quintic."""

    PARAMETERS = {
        "start": "q at t = 0, one value per joint",
        "goal": "q at t = duration, one value per joint",
        "duration": "motion time T (s), > 0",
    }

    def __init__(self, joint_names: list[str], start, goal, duration: float):
        self.joint_names = list(joint_names)
        n = len(self.joint_names)
        self.start = per_joint("start", start, n, broadcast=False)
        self.goal = per_joint("goal", goal, n, broadcast=False)
        self.duration = _positive("duration", duration)
        self.rate = 1.0 / self.duration
        self._delta = self.goal - self.start

    @classmethod
    def default_data(cls, model):
        n = len(joint_names(model))
        return {"start": [0.0] * n, "goal": [math.pi / 10] * n, "duration": 2.0}

    @classmethod
    def from_model(cls, model, **data):
        return cls(joint_names(model), **data)

    def __call__(self, t: float) -> Reference:
        T = self.duration
        s, ds, dds = quintic(min(max(t / T, 0.0), 1.0))
        if not 0.0 < t < T:
            ds = dds = 0.0
        d = self._delta
        return self.start + d * s, d * (ds / T), d * (dds / (T * T))


class Sines(Trajectory):
    """Sum of sines per joint, persistently exciting: q_j = o_j + sum_k A_jk sin(2 pi f_jk t)."""

    PARAMETERS = {
        "offset": "o, one value per joint",
        "amplitudes": "A, K values per joint, joint after joint (n K values)",
        "frequencies": "f (Hz), >= 0, laid out as amplitudes",
    }

    def __init__(self, joint_names: list[str], offset, amplitudes, frequencies):
        self.joint_names = list(joint_names)
        n = len(self.joint_names)
        self.offset = per_joint("offset", offset, n, broadcast=False)
        amplitudes = per_joint("amplitudes", amplitudes, broadcast=False)
        if amplitudes.size == 0 or amplitudes.size % n:
            raise ValueError(f"amplitudes: {amplitudes.size} values, need K > 0 per joint ({n} joints)")
        frequencies = per_joint("frequencies", frequencies, amplitudes.size, broadcast=False)
        if np.any(frequencies < 0):
            raise ValueError(f"frequencies must be >= 0, got {frequencies.tolist()}")
        self.amplitudes = amplitudes.reshape(n, -1)
        self.angular = 2 * math.pi * frequencies.reshape(n, -1)
        self._a_w = self.amplitudes * self.angular
        self._a_w2 = self._a_w * self.angular

    @classmethod
    def default_data(cls, model):
        n = len(joint_names(model))
        base = np.array([0.3, 0.7, 1.9])
        return {
            "offset": [0.0] * n,
            "amplitudes": [0.1] * (3 * n),
            "frequencies": np.concatenate([base * (1 + 0.1 * j) for j in range(n)]).tolist(),
        }

    @classmethod
    def from_model(cls, model, **data):
        return cls(joint_names(model), **data)

    def __call__(self, t: float) -> Reference:
        phase = self.angular * t
        s, c = np.sin(phase), np.cos(phase)
        return (
            self.offset + (self.amplitudes * s).sum(axis=1),
            (self._a_w * c).sum(axis=1),
            -(self._a_w2 * s).sum(axis=1),
        )


class CartesianPath(Trajectory):
    """Joint motion of a Cartesian tool path by inverse kinematics from the MJCF (Pinocchio):
    Newton on the tool position, q' = J^-1 x', q'' = J^-1 (x'' - J' q').

    At construction the path is solved on a grid of ``grid_step`` by continuation from
    ``initial_guess`` (which picks the arm's branch, e.g. elbow up) and checked: every way-point
    reachable, the Jacobian's smallest singular value at least ``min_singular_value`` all along.
    A call starts Newton from the grid's second-order Taylor guess, so it converges in one step;
    a call at a grid time (a loop sampled at ``grid_step``, in the path's first period) returns
    the grid's solution, which is what the solve gives there.
    Subclasses give ``tool_path(t) -> (x, x', x'')`` and the way-point ``segment`` of a time.
    """

    grid_step = 1e-3

    def _solve_path(self, kinematics: ToolKinematics, waypoints: np.ndarray, initial_guess,
                    min_singular_value: float, horizon: float) -> None:
        self.kinematics = kinematics
        self.joint_names = kinematics.joint_names
        self.waypoints = waypoints
        guess = per_joint("initial_guess", initial_guess, 3, broadcast=False)
        self.min_singular_value = _nonnegative("min_singular_value", min_singular_value)
        q, first = guess, None
        for i, point in enumerate(waypoints):
            q, _, residual = kinematics.solve_position(point, q)
            if residual > kinematics.tolerance:
                raise ValueError(
                    f"way-point {i} {point.tolist()} is out of reach of the tool: inverse "
                    f"kinematics leaves {residual:.3g} m"
                )
            first = q if first is None else first
        steps = max(int(math.ceil(horizon / self.grid_step)), 1)
        times = np.linspace(0.0, horizon, steps + 1)
        self._grid_dt = horizon / steps
        self._grid_times = times
        self._grid = np.zeros((steps + 1, 3, 3))
        q = first
        for k, t in enumerate(times):
            try:
                q, dq, ddq = kinematics.joint_motion(*self.tool_path(t), q)
            except ValueError as error:
                raise ValueError(
                    f"segment {self.segment(t)} leaves the workspace near t = {t:.4f} s: {error}"
                ) from None
            sigma = kinematics.smallest_singular_value(q)
            if sigma < self.min_singular_value:
                x = self.tool_path(t)[0]
                raise ValueError(
                    f"segment {self.segment(t)} passes near a singularity at "
                    f"{np.round(x, 4).tolist()} (t = {t:.4f} s): smallest singular value of the "
                    f"tool Jacobian {sigma:.3g} m/rad < min_singular_value {self.min_singular_value:g}"
                )
            self._grid[k] = (q, dq, ddq)
        self._horizon = horizon

    @abstractmethod
    def tool_path(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, x', x'') of the tool at path time ``t``."""

    @abstractmethod
    def segment(self, t: float) -> str:
        """Which segment of the path time ``t`` is on (for error messages)."""

    def _path_time(self, t: float) -> float:
        return min(max(t, 0.0), self._horizon)

    def __call__(self, t: float) -> Reference:
        t = self._path_time(t)
        k = int(round(t / self._grid_dt))
        q, dq, ddq = self._grid[k]
        if t == self._grid_times[k]:
            # the grid's own solution: Newton from it stops at once (its residual is within
            # tolerance), and q', q'' follow from the same J(q), so the solve would return it
            return q.copy(), dq.copy(), ddq.copy()
        delta = t - k * self._grid_dt
        guess = q + delta * (dq + 0.5 * delta * ddq)
        return self.kinematics.joint_motion(*self.tool_path(t), guess)


def _waypoints(value, count: Optional[int] = None) -> np.ndarray:
    flat = per_joint("waypoints", value, broadcast=False)
    if flat.size % 3:
        raise ValueError(f"waypoints: {flat.size} values given, need 3 (x, y, z) per way-point")
    points = flat.reshape(-1, 3)
    if count is not None and len(points) != count:
        raise ValueError(f"waypoints: {len(points)} way-points given, {count} expected")
    if len(points) < 2:
        raise ValueError(f"waypoints: {len(points)} way-point given, at least 2 needed")
    return points


_ARM_PARAMETERS = {
    "initial_guess": "joint positions where the inverse kinematics of the first way-point starts "
                     "(picks the branch, e.g. elbow up)",
    "min_singular_value": "smallest admissible singular value of the tool Jacobian along the path "
                          "(m/rad), >= 0",
    "tool_frame": "MJCF site (or body) that follows the path",
}
_ARM_DEFAULTS = {"initial_guess": [0.0, -0.5, 1.2], "min_singular_value": 0.1, "tool_frame": "tool"}


class ArmLines(CartesianPath):
    """Straight tool segments between way-points, each with the rest-to-rest quintic time law
    (Choi 2003: six line segments, joint speeds about 3 rad/s). ``closed``: the last way-point
    joins the first and the path repeats (period N T)."""

    PARAMETERS = {
        "waypoints": "tool way-points [x0, y0, z0, x1, ...] (m), at least 2",
        "segment_time": "time T of each segment (s), > 0",
        "closed": "join the last way-point to the first and repeat",
        **_ARM_PARAMETERS,
    }

    def __init__(self, kinematics: ToolKinematics, waypoints, segment_time: float, closed: bool,
                 initial_guess, min_singular_value: float):
        points = _waypoints(waypoints)
        self.segment_time = _positive("segment_time", segment_time)
        self.closed = bool(closed)
        ends = np.roll(points, -1, axis=0) if self.closed else points[1:]
        self._starts, self._deltas = points[: len(ends)], ends - points[: len(ends)]
        self.segments = len(ends)
        period = self.segments * self.segment_time
        self.duration = math.inf if self.closed else period
        self.period = period
        self.rate = 1.0 / self.segment_time
        self._solve_path(kinematics, points, initial_guess, min_singular_value, period)
        if self.closed:
            q_start, q_end = self._grid[0, 0], self._grid[-1, 0]
            if np.abs(q_end - q_start).max() > 1e-6:
                raise ValueError(
                    f"the closed path comes back in another joint configuration "
                    f"({q_end.round(4).tolist()} instead of {q_start.round(4).tolist()})"
                )

    @classmethod
    def default_data(cls, model):
        return {
            "waypoints": [0.75, 0.0, 0.05, 0.63, 0.31, 0.17, 0.37, 0.31, 0.43,
                          0.25, 0.0, 0.55, 0.37, -0.31, 0.43, 0.63, -0.31, 0.17],
            "segment_time": 0.5,
            "closed": True,
            **_ARM_DEFAULTS,
        }

    @classmethod
    def from_model(cls, model, tool_frame: str, **data):
        return cls(ToolKinematics(model, tool_frame), **data)

    def _path_time(self, t: float) -> float:
        return t % self.period if self.closed else super()._path_time(t)

    def _index(self, t: float) -> tuple[int, float]:
        i = min(int(t / self.segment_time), self.segments - 1)
        return i, t / self.segment_time - i

    def segment(self, t: float) -> str:
        i = self._index(t)[0]
        return f"{i} (way-point {i} -> {(i + 1) % len(self.waypoints)})"

    def tool_path(self, t: float):
        i, tau = self._index(t)
        s, ds, dds = quintic(tau)
        T, d = self.segment_time, self._deltas[i]
        return self._starts[i] + d * s, d * (ds / T), d * (dds / (T * T))


class ArmTrapezoidLine(CartesianPath):
    """One straight tool line with a trapezoidal speed law (Nicosia-Tomei 1993, section 5):
    constant acceleration a up to the peak speed v, cruise, constant deceleration; then at rest."""

    PARAMETERS = {
        "waypoints": "start and end of the line [x0, y0, z0, x1, y1, z1] (m)",
        "peak_speed": "cruise tool speed v (m/s), > 0",
        "acceleration": "tool acceleration and deceleration a (m/s^2), > 0; the line must be at "
                        "least v^2 / a long",
        **_ARM_PARAMETERS,
    }

    def __init__(self, kinematics: ToolKinematics, waypoints, peak_speed: float,
                 acceleration: float, initial_guess, min_singular_value: float):
        points = _waypoints(waypoints, 2)
        self.peak_speed = _positive("peak_speed", peak_speed)
        self.acceleration = _positive("acceleration", acceleration)
        delta = points[1] - points[0]
        self.length = float(np.linalg.norm(delta))
        v, a = self.peak_speed, self.acceleration
        if self.length < v * v / a:
            raise ValueError(
                f"line of {self.length:.4g} m too short to reach peak_speed {v:g} m/s with "
                f"acceleration {a:g} m/s^2: it needs at least v^2 / a = {v * v / a:.4g} m"
            )
        self._start, self._unit = points[0], delta / self.length
        self.ramp_time = v / a
        self.duration = 2 * self.ramp_time + (self.length - v * v / a) / v
        self._solve_path(kinematics, points, initial_guess, min_singular_value, self.duration)

    @classmethod
    def default_data(cls, model):
        return {"waypoints": [0.6, -0.4, 0.3, 0.6, 0.4, 0.3], "peak_speed": 1.5,
                "acceleration": 5.0, **_ARM_DEFAULTS}

    @classmethod
    def from_model(cls, model, tool_frame: str, **data):
        return cls(ToolKinematics(model, tool_frame), **data)

    def arc_length(self, t: float) -> tuple[float, float, float]:
        """(sigma, sigma', sigma''): distance travelled along the line and its derivatives."""
        v, a, ta, T = self.peak_speed, self.acceleration, self.ramp_time, self.duration
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t < ta:
            return 0.5 * a * t * t, a * t, a
        if t <= T - ta:
            return 0.5 * v * ta + v * (t - ta), v, 0.0
        if t < T:
            r = T - t
            return self.length - 0.5 * a * r * r, a * r, -a
        return self.length, 0.0, 0.0

    def segment(self, t: float) -> str:
        return "0 (way-point 0 -> 1)"

    def tool_path(self, t: float):
        s, ds, dds = self.arc_length(t)
        u = self._unit
        return self._start + u * s, u * ds, u * dds


class FourierSeries(Trajectory):
    """Excitation path, one finite Fourier series per joint (Swevers et al. 1997; Gaz et al.,
    RA-L 2019: N = 5 harmonics of w_f = 0.15 pi rad/s on the Panda), ``fourier`` module:

        q_i = q_i0 + sum_l [a_il / (w_f l) sin(w_f l t) - b_il / (w_f l) cos(w_f l t)]

    run for ``periods`` periods 2 pi / w_f, at rest at both ends (q' = q'' = 0) and held there
    before and after. Coefficients drawn from ``seed`` (standard normal) are projected onto
    rest at t = 0 and q(0) = q0 (``fourier.at_rest``), then scaled per joint to the largest
    path inside the middle ``margin`` of the position range, ``margin`` times the velocity and
    acceleration limits (``fourier.scale_to_limits``: the tightest of the three is met). Given
    ``coefficients`` are used as they are and refused unless at rest and inside those limits.
    Limits default to the robot description's (``kinematics.joint_limits``)."""

    PARAMETERS = {
        "harmonics": "number N of harmonics per joint, >= 2",
        "base_frequency": "base frequency w_f (rad/s), > 0: the period is 2 pi / w_f",
        "periods": "periods run before the path stops at rest, >= 1",
        "seed": "seed of the drawn coefficients (numpy default_rng, standard normal), >= 0",
        "coefficients": "a_i1..a_iN, b_i1..b_iN for each joint in turn (rad/s), used as given; "
                        "all zero: drawn from seed and scaled to the limits",
        "center": "q0, one value per joint: the mean position (and the start of a drawn path)",
        "position_lower": "lowest joint position, one value per joint (rad or m)",
        "position_upper": "highest joint position, one value per joint (rad or m)",
        "velocity_limit": "largest |q'|, one value per joint (rad/s or m/s), > 0",
        "acceleration_limit": "largest |q''|, one value per joint (rad/s^2 or m/s^2), > 0",
        "margin": "share of each limit the path may use, 0 < margin <= 1 (of the position "
                  "range: its middle part)",
    }
    FALLBACK_RANGE = math.pi
    """Position range [-pi, pi] of a joint whose description declares none (an MJCF hinge
    without ``range``)."""
    FALLBACK_VELOCITY = 2.0
    """Velocity limit of a joint whose description declares none (MJCF has no such field)."""
    DEFAULT_ACCELERATION = 10.0
    """Acceleration limit where none is given (URDF and MJCF declare none)."""

    def __init__(self, joint_names: list[str], harmonics: int, base_frequency: float,
                 periods: int, seed: int, coefficients, center, position_lower, position_upper,
                 velocity_limit, acceleration_limit, margin: float):
        self.joint_names = list(joint_names)
        n = len(self.joint_names)
        self.harmonics = _count("harmonics", harmonics, 2,
                                " (with one, a path at rest at its ends does not move)")
        self.base_frequency = _positive("base_frequency", base_frequency)
        self.periods = _count("periods", periods, 1)
        self.seed = _count("seed", seed, 0)
        self.margin = _positive("margin", margin)
        if self.margin > 1:
            raise ValueError(f"margin must be <= 1, got {self.margin}")
        self.lower = per_joint("position_lower", position_lower, n)
        self.upper = per_joint("position_upper", position_upper, n)
        self.velocity_limit = per_joint("velocity_limit", velocity_limit, n)
        self.acceleration_limit = per_joint("acceleration_limit", acceleration_limit, n)
        self.center = per_joint("center", center, n)
        for name, values in (("velocity_limit", self.velocity_limit),
                             ("acceleration_limit", self.acceleration_limit),
                             ("position range", self.upper - self.lower)):
            if np.any(values <= 0) or not np.all(np.isfinite(values)):
                raise ValueError(f"{name} must be finite and > 0 on every joint, got "
                                 f"{np.round(values, 6).tolist()}")
        mid, half = (self.upper + self.lower) / 2, (self.upper - self.lower) / 2
        outside = np.abs(self.center - mid) >= self.margin * half
        if np.any(outside):
            j = int(np.flatnonzero(outside)[0])
            raise ValueError(
                f"center {self.center[j]:g} of joint {self.joint_names[j]!r} is outside the middle "
                f"margin {self.margin:g} of its range [{self.lower[j]:g}, {self.upper[j]:g}]")
        w, N = self.base_frequency, self.harmonics
        given = per_joint("coefficients", coefficients, broadcast=False)
        self.drawn = not np.any(given)
        if self.drawn:
            a, b = fourier.at_rest(*np.random.default_rng(self.seed).standard_normal((2, n, N)))
            scale = fourier.scale_to_limits(a, b, w, self.center, self.lower, self.upper,
                                            self.velocity_limit, self.acceleration_limit,
                                            self.margin)
            a, b = a * scale[:, None], b * scale[:, None]
        else:
            if given.size != 2 * N * n:
                raise ValueError(f"coefficients: {given.size} values given, 2 N n = {2 * N * n} "
                                 f"expected (N = {N} harmonics, {n} joints)")
            a, b = given.reshape(n, 2, N)[:, 0].copy(), given.reshape(n, 2, N)[:, 1].copy()
            self._check_rest(a, b)
        self.a, self.b = a, b
        self.period = 2 * math.pi / w
        self.duration = self.periods * self.period
        self.usage = self._usage()
        if not self.drawn:
            self._check_limits()
        self._start = self.center + fourier.derivative(np.zeros(1), a, b, w, 0)[:, 0]
        self(0.5 * self.period)  # its compiled kernel loaded (or compiled) now

    def _check_rest(self, a: np.ndarray, b: np.ndarray) -> None:
        velocity, acceleration = fourier.rest_residual(a, b, self.base_frequency)
        l = np.arange(1, self.harmonics + 1)
        for what, values, size in (
                ("q'(0) = sum a", velocity, np.abs(a).sum(axis=1)),
                ("q''(0) = w_f sum l b", acceleration, self.base_frequency * np.abs(b) @ l)):
            bad = np.flatnonzero(np.abs(values) > 1e-9 * size)
            if bad.size:
                j = int(bad[0])
                raise ValueError(f"coefficients of joint {self.joint_names[j]!r} do not start at "
                                 f"rest: {what} = {values[j]:.3g}")

    def _usage(self) -> dict[str, np.ndarray]:
        """Share of each limit the path uses, per joint: position max |q - mid| / half range,
        velocity max |q'| / limit, acceleration max |q''| / limit (exact extremes)."""
        mid, half = (self.upper + self.lower) / 2, (self.upper - self.lower) / 2
        usage = {}
        for order, key in enumerate(("position", "velocity", "acceleration")):
            low, high = fourier.extremes(self.a, self.b, self.base_frequency, order)
            if order == 0:
                usage[key] = np.maximum(high + self.center - mid, mid - low - self.center) / half
            else:
                limit = self.velocity_limit if order == 1 else self.acceleration_limit
                usage[key] = np.maximum(-low, high) / limit
        return usage

    def _check_limits(self) -> None:
        for key, share in self.usage.items():
            over = np.flatnonzero(share > self.margin * (1 + 1e-12))
            if over.size:
                j = int(over[0])
                raise ValueError(
                    f"the given coefficients take joint {self.joint_names[j]!r} to "
                    f"{share[j]:.4g} of its {key} limit, beyond the margin {self.margin:g}")

    @classmethod
    def default_data(cls, model):
        names, lower, upper, velocity = joint_limits(model)
        unlimited = ~(np.isfinite(lower) & np.isfinite(upper))
        lower = np.where(unlimited, -cls.FALLBACK_RANGE, lower)
        upper = np.where(unlimited, cls.FALLBACK_RANGE, upper)
        velocity = np.where(np.isfinite(velocity) & (velocity > 0), velocity,
                            cls.FALLBACK_VELOCITY)
        return {
            "harmonics": 5,
            "base_frequency": 0.15 * math.pi,
            "periods": 1,
            "seed": 0,
            "coefficients": [0.0],
            "center": ((lower + upper) / 2).tolist(),
            "position_lower": lower.tolist(),
            "position_upper": upper.tolist(),
            "velocity_limit": velocity.tolist(),
            "acceleration_limit": [cls.DEFAULT_ACCELERATION] * len(names),
            "margin": 0.9,
        }

    @classmethod
    def from_model(cls, model, **data):
        return cls(joint_names(model), **data)

    def __call__(self, t: float) -> Reference:
        n = len(self.joint_names)
        q, dq, ddq = np.empty(n), np.empty(n), np.empty(n)
        self.into(t, q, dq, ddq)
        return q, dq, ddq

    def into(self, t, q, dq, ddq, time_scale=1.0) -> None:
        if 0.0 < t < self.duration:
            fourier_series(t, self.base_frequency, self.a, self.b, self.center, time_scale,
                           q, dq, ddq)
        else:  # before the start and after the end: at rest at the start point
            q[:] = self._start
            dq[:] = 0.0
            ddq[:] = 0.0


def _count(name: str, value: Any, least: int, why: str = "") -> int:
    try:
        ok = not isinstance(value, bool) and float(value) == int(value) >= least
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be an integer >= {least}{why}, got {value!r}")
    return int(value)


@njit(cache=True)
def fourier_series(t, w, a, b, center, time_scale, q, dq, ddq):
    """(q_d, time_scale q_d', time_scale^2 q_d'') of FourierSeries at t into q, dq, ddq."""
    scale2 = time_scale * time_scale
    for i in range(a.shape[0]):
        position = velocity = acceleration = 0.0
        for k in range(a.shape[1]):
            wl = w * (k + 1)
            c, s = math.cos(wl * t), math.sin(wl * t)
            position += (a[i, k] * s - b[i, k] * c) / wl
            velocity += a[i, k] * c + b[i, k] * s
            acceleration += wl * (b[i, k] * c - a[i, k] * s)
        q[i] = center[i] + position
        dq[i] = velocity * time_scale
        ddq[i] = acceleration * scale2


TRAJECTORIES: dict[str, type[Trajectory]] = {
    "tr_circle": TRCircle,
    "xy_circle": XYCircle,
    "arm_lines": ArmLines,
    "arm_trapezoid_line": ArmTrapezoidLine,
    "setpoint": Setpoint,
    "min_jerk": MinJerk,
    "sines": Sines,
    "fourier": FourierSeries,
}


def default_data(name: str, model: str | Path) -> dict:
    """The data ``make_trajectory(name, model)`` uses where none is given."""
    return _class(name).default_data(model)


def _class(name: str) -> type[Trajectory]:
    if name not in TRAJECTORIES:
        raise ValueError(f"unknown trajectory {name!r}: one of {', '.join(TRAJECTORIES)}")
    return TRAJECTORIES[name]


def make_trajectory(name: str, model: str | Path, **data) -> Trajectory:
    """The generator ``name`` for ``model`` (name, MJCF or URDF path) with ``data`` over its
    defaults."""
    cls = _class(name)
    unknown = sorted(set(data) - set(cls.PARAMETERS))
    if unknown:
        raise ValueError(
            f"{name} takes no {', '.join(unknown)}; its data are {', '.join(cls.PARAMETERS)}"
        )
    return cls.from_model(model, **{**cls.default_data(model), **data})


SCHEDULE_PARAMETERS = ("trajectory", "model", "start_time", "time_scale", "publish_ahead",
                       "use_sim_time")
"""trajectory_node parameters besides the generator's data."""


class Schedule:
    """Maps a state stamp to generator time, tau = offset + time_scale * (stamp - start_time),
    and evaluates the generator there with the chain rule (q', q'' scaled by time_scale, its
    square). Before ``start_time`` the reference holds the start point, at rest."""

    def __init__(self, trajectory: Trajectory, start_time: float = 0.0, time_scale: float = 1.0,
                 offset: float = 0.0):
        self.trajectory = trajectory
        self.start_time = float(start_time)
        if not math.isfinite(self.start_time):
            raise ValueError(f"start_time must be finite, got {start_time}")
        self.time_scale = _nonnegative("time_scale", time_scale)
        self.offset = float(offset)

    @classmethod
    def from_parameters(cls, values: dict) -> "Schedule":
        """The schedule trajectory_node starts with from its parameter ``values`` (a params
        file's ``ros__parameters``): ``trajectory``, ``model``, the generator's data (missing:
        its defaults), ``start_time`` and ``time_scale``. Unknown names raise ValueError."""
        name, model = values.get("trajectory", "tr_circle"), values.get("model", "tr_robot")
        if name not in TRAJECTORIES:
            raise ValueError(f"unknown trajectory {name!r}: one of {', '.join(TRAJECTORIES)}")
        keys = default_data(name, model)
        unknown = sorted(set(values) - set(keys) - set(SCHEDULE_PARAMETERS))
        if unknown:
            raise ValueError(f"trajectory_node ({name}) has no parameter {', '.join(unknown)}")
        data = {key: values[key] for key in keys if key in values}
        return cls(make_trajectory(name, model, **data), float(values.get("start_time", 0.0)),
                   float(values.get("time_scale", 1.0)))

    def time(self, stamp: float) -> float:
        return self.offset + self.time_scale * max(stamp - self.start_time, 0.0)

    def __call__(self, stamp: float) -> Reference:
        """(q_d, q_d', q_d'') at ``stamp``, new arrays (``into``)."""
        n = len(self.trajectory.joint_names)
        q, dq, ddq = np.empty(n), np.empty(n), np.empty(n)
        self.into(stamp, q, dq, ddq)
        return q, dq, ddq

    def into(self, stamp: float, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> None:
        """(q_d, q_d', q_d'') at ``stamp`` written into q, dq, ddq (``Trajectory.into``)."""
        if stamp < self.start_time:
            self.trajectory.into(self.time(stamp), q, dq, ddq)
            dq[:] = 0.0
            ddq[:] = 0.0
        else:
            scale = self.time_scale
            self.trajectory.into(self.offset + scale * (stamp - self.start_time), q, dq, ddq, scale)

    def replaced(self, trajectory: Trajectory, start_time: float, time_scale: float,
                 stamp: Optional[float], tolerance: float = 1e-9) -> "Schedule":
        """The schedule that takes over at ``stamp`` without a position jump.

        The generator time is re-phased: kept where it is, or where ``rate * t`` is kept when
        only the generator's rate changes. Raises ValueError when q_d would still jump by more
        than ``tolerance``. With no stamp yet (nothing published), any change goes.
        """
        if stamp is None:
            return Schedule(trajectory, start_time, time_scale)
        tau = self.time(stamp)
        old = self.trajectory
        if type(old) is type(trajectory) and old.rate is not None and trajectory.rate:
            tau *= old.rate / trajectory.rate
        candidate = Schedule(trajectory, start_time, time_scale)
        candidate.offset = tau - candidate.time(stamp)
        jump = np.abs(candidate(stamp)[0] - self(stamp)[0])
        j = int(np.argmax(jump))
        if jump[j] > tolerance:
            raise ValueError(
                f"the change would make q_d of joint {trajectory.joint_names[j]!r} jump by "
                f"{jump[j]:.3g} at t = {stamp:.6f} s: refused (once the reference runs, only "
                f"changes of speed, time_scale and start_time go, re-phased)"
            )
        return candidate
