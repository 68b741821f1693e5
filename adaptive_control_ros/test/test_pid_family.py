"""PID-family laws on arm3, closed loops in-process (issue 5): Choi's auto-tuning PID on the six-
line path, Nicosia-Tomei's robust tracking and self-tuning regulator, the sampled-data limit and
the sign convention. Numbers measured here are the ones in docs/pid_family.md."""
from __future__ import annotations

import re
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from adaptive_control_ros.laws.pid_family import (
    LIMIT_FRACTION,
    PID_LAWS,
    AutotuningPidGains,
    AutotuningPidLaw,
    PidGains,
    PidLaw,
    RobustGains,
    RobustLaw,
    SampledDataLimit,
    SelfTuningGains,
    SelfTuningLaw,
    smallest_inertia,
)
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.runner import run_closed_loop
from plant_sim_ros.plant import MujocoPlant
from trajectory_ros.generators import make_trajectory

SETPOINT = np.full(3, np.pi / 10)          # Nicosia-Tomei Theorem 2 run: q_d = pi/10 each
PRINTED_THETA = [0.0, -250.0, -50.0]       # their theta^(0)
ZERO = np.zeros(3)
HEXAGON = [0.75, 0.0, 0.05, 0.63, 0.31, 0.17, 0.37, 0.31, 0.43,   # tool way-points (m): peak
           0.25, 0.0, 0.55, 0.37, -0.31, 0.43, 0.63, -0.31, 0.17]  # joint speeds 2.9, 2.7, 2.6
LINE = [0.6, -0.4, 0.3, 0.6, 0.4, 0.3]                               # 0.8 m, 0.83 s


@pytest.fixture(scope="module")
def arm3():
    return RobotModel("arm3")


def memo(reference):
    """The reference sampled once per sim time (runs on the same period share it)."""
    table = {}

    def cached(t):
        if t not in table:
            table[t] = reference(t)
        return table[t]

    cached.trajectory = reference
    return cached


@pytest.fixture(scope="module")
def hexagon():
    """Choi 2003: six 0.5 s quintic tool lines (trajectory_ros arm_lines, period 3 s)."""
    return memo(make_trajectory("arm_lines", "arm3", waypoints=HEXAGON, segment_time=0.5,
                                closed=True, initial_guess=[0.0, -0.5, 1.2]))


@pytest.fixture(scope="module")
def line():
    """Nicosia-Tomei 1993: one tool line, trapezoidal speed law, peak 1.5 m/s."""
    return memo(make_trajectory("arm_trapezoid_line", "arm3", waypoints=LINE, peak_speed=1.5,
                                acceleration=5.0, initial_guess=[0.0, -0.5, 1.2]))


def setpoint(t):
    return SETPOINT, ZERO, ZERO


def gravity(q) -> np.ndarray:
    """g(q) as MuJoCo simulates it: the bias force at rest."""
    plant = MujocoPlant("arm3", initial_position=q)
    return plant.data.qfrc_bias.copy()


class Recorder:
    """A law that also keeps its sliding variable after every step."""

    def __init__(self, law):
        self.law, self.s = law, []
        self.parameter_estimate, self.gain = law.parameter_estimate, law.gain
        self.warning = law.warning

    def compute(self, *args):
        u = self.law.compute(*args)
        self.s.append(self.law.sliding_variable.copy())
        return u


def run(law, reference, duration, dt, q0):
    plant = MujocoPlant("arm3", control_period=dt, physics_dt=dt, initial_position=q0)
    return run_closed_loop(plant, law, reference, duration)


# -- sign convention and gains ---------------------------------------------------------------
def test_sign_convention(arm3):
    """Every law's effort is the seed's tau or u, positive along the MJCF joint axis: with
    q < q_d every effort is positive, and theta^ = g(q_d) alone holds the arm still at q_d."""
    dt = 1e-3
    q_d, q = SETPOINT, SETPOINT - 0.01
    for name, (law_type, gains_type) in PID_LAWS.items():
        law = law_type(arm3, gains_type(), dt)
        u = law.compute(q, ZERO, q_d, ZERO, ZERO, ZERO).copy()
        assert np.all(u > 0), (name, u)
    pid = PidLaw(arm3, PidGains(), dt)
    pid.compute(q, ZERO, q_d, ZERO, ZERO, ZERO)
    assert np.all(pid.sliding_variable > 0)            # Choi: e = q_d - q
    robust = RobustLaw(arm3, RobustGains(), dt)
    robust.compute(q, ZERO, q_d, ZERO, ZERO, ZERO)
    assert np.all(robust.sliding_variable < 0)         # Nicosia-Tomei: e2 from q - q_d

    g = gravity(q_d)
    assert g[0] == 0.0 and np.all(np.sign(PRINTED_THETA[1:]) == np.sign(g[1:]))
    law = SelfTuningLaw(arm3, SelfTuningGains(theta_initial=list(g), estimate_rate=[0.0]), dt)
    plant = MujocoPlant("arm3", control_period=dt, physics_dt=dt, initial_position=q_d)
    for _ in range(100):
        u = law.compute(plant.position.copy(), plant.velocity.copy(), q_d, ZERO, ZERO,
                        plant.applied_effort)
        plant.step(u)
    np.testing.assert_allclose(u, g, atol=1e-6)
    assert np.abs(plant.position - q_d).max() < 1e-7


@pytest.mark.parametrize("law_type, gains, reason", [
    (PidLaw, PidGains(Kp=[10.0], KI=[60.0]), "Kp^2 > 2 KI"),
    (PidLaw, PidGains(K=[0.0]), "K must be positive"),
    (PidLaw, PidGains(gamma=-1.0), "gamma must be positive"),
    (PidLaw, PidGains(K=[1.0, 2.0]), "K: 2 values given, 3 expected (or one for all)"),
    (PidLaw, PidGains(limit_action="ignore"), "limit_action"),
    (AutotuningPidLaw, AutotuningPidGains(K=[2000.0]), "exceeds K_max"),
    (RobustLaw, RobustGains(k=2000.0), "k = 2000 1/s is beyond the sampled-data limit"),
    (SelfTuningLaw, SelfTuningGains(l1_initial=500.0, l1_max=400.0), "exceeds l1_max"),
    (SelfTuningLaw, SelfTuningGains(theta_initial=[0.0, 1.0]), "theta_initial: 2 values"),
])
def test_bad_gains_are_refused_with_reason(arm3, law_type, gains, reason):
    with pytest.raises(ValueError, match=re.escape(reason)):
        law_type.validate_gains(gains, arm3, 1e-3)
    with pytest.raises(ValueError):
        law_type(arm3, gains, 1e-3)


@pytest.mark.parametrize("name", ["pid", "autotuning_pid", "robust", "self_tuning"])
def test_config_files_hold_valid_gains_at_1ms(arm3, name):
    """config/arm3_<law>.yaml selects the law and sets every gain; all accepted at 1 ms."""
    path = Path(__file__).resolve().parents[1] / "config" / f"arm3_{name}.yaml"
    values = yaml.safe_load(path.read_text())["/**"]["ros__parameters"]
    assert values.pop("controller") == name and values.pop("model") == "arm3"
    law_type, gains_type = PID_LAWS[name]
    assert set(values) == {f.name for f in fields(gains_type)}
    assert law_type.validate_gains(gains_type(**values), arm3, 1e-3) is None


def test_autotuning_rule_reset_and_bound(arm3):
    """K^_i' = Gamma_i s_i^2 only outside |s_i| <= Kp_i |e_i|_t; reset_gains gives K^(0);
    new gains keep K^; K^ never passes K_max."""
    dt = 1e-3
    gains = AutotuningPidGains(tuning_rate=[100.0, 200.0, 300.0], K_max=[50.0])
    law = AutotuningPidLaw(arm3, gains, dt)
    e = np.array([0.01, 0.03, -0.05])                 # s = 20 e here: 0.2 inside, 0.6, -1.0 out
    law.compute(SETPOINT - e, ZERO, SETPOINT, ZERO, ZERO, ZERO)
    s = law.sliding_variable
    np.testing.assert_allclose(s, 20 * e + 100 * e * dt)
    np.testing.assert_allclose(law.gain, 0.1 + np.array([0.0, 200.0, 300.0]) * s ** 2 * dt)
    tuned = law.gain.copy()
    law.set_gains(AutotuningPidGains(tuning_rate=[0.0], K_max=[50.0]))
    np.testing.assert_array_equal(law.gain, tuned)
    law.reset_gains()
    np.testing.assert_array_equal(law.gain, [0.1, 0.1, 0.1])
    law.set_gains(gains)
    for _ in range(200):
        law.compute(SETPOINT - 1.0, ZERO, SETPOINT, ZERO, ZERO, ZERO)
    np.testing.assert_array_equal(law.gain, [50.0, 50.0, 50.0])


def test_integral_anti_windup(arm3):
    """The integral is clamped to integral_limit and frozen while the last command exceeded the
    law's effort limit in the direction the error pushes (no effort echo is read: the applied
    effort passed is ignored); it integrates where the command is within the limit."""
    dt = 1e-3
    law = PidLaw(arm3, PidGains(integral_limit=[0.05]), dt)
    e = np.array([0.5, 0.5, -0.5])
    for _ in range(300):
        law.compute(SETPOINT - e, ZERO, SETPOINT, ZERO, ZERO, None)
    np.testing.assert_allclose(law.integral, [0.05, 0.05, -0.05])
    law.reset()
    law.compute(SETPOINT - e, ZERO, SETPOINT, ZERO, ZERO, None)
    first = law.integral.copy()
    limit = np.abs(law.effort) * [0.5, 2.0, 0.5]       # joints 1, 3 beyond the limit, 2 within
    law.set_effort_limit(limit)
    law.compute(SETPOINT - e, ZERO, SETPOINT, ZERO, ZERO, np.full(3, 1e6))
    np.testing.assert_allclose(law.integral, first + [0.0, 0.5 * dt, 0.0])


# -- Choi 2003 on the six-line path ----------------------------------------------------------
def test_choi_autotuning_on_six_line_path(arm3, hexagon):
    """Kp = 20, KI = 100, gamma = 0.5, K^(0) = 0.1, |e_i|_t = 0.02 rad, Gamma = 3000, 1 ms:
    K^ rises exactly while |s_i| is outside the non-tuning region and stops inside it; from
    the second pass on |e_i| < 0.02 rad; without tuning the loop is far worse (unstable)."""
    dt = 1e-3
    gains = AutotuningPidGains()
    law = Recorder(AutotuningPidLaw(arm3, gains, dt))
    log = run(law, hexagon, 12.0, dt, hexagon(0.0)[0])
    s = np.array(law.s)
    rise = np.diff(log.gain, axis=0)
    outside = np.abs(s[1:]) > 20 * 0.02
    assert np.all(rise[outside] > 0) and np.all(rise[~outside] == 0)
    np.testing.assert_allclose(rise[outside], (3000 * s[1:] ** 2 * dt)[outside], rtol=1e-9)
    assert np.all(log.gain[1000] > 100 * 0.1)          # measured K^(1 s) = [157, 290, 42]
    assert np.all(log.gain[-1] < gains.K_max[0])
    assert np.all(log.gain[6000] == log.gain[-1])       # no tuning in passes 3, 4 (last at 3.6 s)
    err = np.abs(log.position_error)
    assert err[log.t >= 3.0].max() < 0.02               # measured 0.0152 rad

    off = AutotuningPidLaw(arm3, AutotuningPidGains(tuning_rate=[0.0]), dt)
    log_off = run(off, hexagon, 6.0, dt, hexagon(0.0)[0])
    err_off = np.abs(log_off.position_error)[log_off.t >= 3.0].max()
    assert err_off > 10 * err[(log.t >= 3.0) & (log.t < 6.0)].max()  # measured: rad, not mrad


# -- Nicosia-Tomei 1993 -----------------------------------------------------------------------
def moving_rms(log, trajectory) -> float:
    """RMS of |q - q_d| after the slow start (from the end of the speed ramp to the end)."""
    sel = log.t >= trajectory.ramp_time
    return float(np.sqrt((np.linalg.norm(log.position_error[sel], axis=1) ** 2).mean()))


@pytest.mark.parametrize("dt, k1_values", [
    (5e-5, (0.0, 100.0, 1000.0)),     # the seed's runs; measured 6.6e-3, 8.5e-4, 2.4e-4 rad
    (1e-3, (0.0, 20.0, 50.0)),        # inside the 1 ms limit; 7.1e-3, 1.7e-3, 1.15e-3 rad
])
def test_robust_tracking_error_falls_as_k1_grows(arm3, line, dt, k1_values):
    """Theorem 1 with k0 = 10, k = 1000 on the trapezoidal line (peak 1.5 m/s): the RMS error
    after the speed ramp decreases as k1 grows, at a period where every k1 is accepted."""
    rms = []
    for k1 in k1_values:
        gains = RobustGains(k1=k1)
        assert RobustLaw.validate_gains(gains, arm3, dt) is None
        log = run(RobustLaw(arm3, gains, dt), line, line.trajectory.duration, dt, line(0.0)[0])
        rms.append(moving_rms(log, line.trajectory))
    assert rms[0] > 3 * rms[1] and rms[1] > 1.3 * rms[2], rms


def test_self_tuning_regulator_reaches_setpoint(arm3):
    """Theorem 2, k = 5, l1^(0) = 200, the printed theta^(0) = [0, -250, -50] with theta^_1
    held at 0, theta^ rate Gamma = 200 on joints 2, 3 (Theorem 2 has 1), T = 0.5 ms: from q = 0
    to q_d = pi/10 under gravity, |q - q_d| < 1e-4 rad from 8.2 s on, theta^ -> g(q_d)."""
    dt = 5e-4
    gains = SelfTuningGains(theta_initial=PRINTED_THETA, estimate_rate=[0.0, 200.0, 200.0],
                            l1_max=300.0, speed_bound=2.5)
    assert SelfTuningLaw.validate_gains(gains, arm3, dt) is None
    log = run(SelfTuningLaw(arm3, gains, dt), setpoint, 12.0, dt, ZERO)
    err = np.abs(log.position_error).max(axis=1)
    assert err[log.t >= 9.0].max() < 1e-4
    np.testing.assert_allclose(log.parameter_estimate[-1], gravity(SETPOINT), atol=0.01)
    assert np.all(log.parameter_estimate[:, 0] == 0.0)    # held
    assert np.abs(log.parameter_estimate).max() <= 250.0
    assert 200.0 <= log.gain.min() and log.gain.max() < 201.0   # l1^ bounded, barely grows
    assert np.linalg.norm(log.dq, axis=1).max() < gains.speed_bound


def test_self_tuning_with_frozen_estimate_keeps_an_error(arm3):
    """theta^ frozen at the printed values: a steady error remains (measured 0.170 rad)."""
    dt = 5e-4
    gains = SelfTuningGains(theta_initial=PRINTED_THETA, estimate_rate=[0.0], l1_max=300.0,
                            speed_bound=2.5)
    log = run(SelfTuningLaw(arm3, gains, dt), setpoint, 12.0, dt, ZERO)
    err = np.abs(log.position_error).max(axis=1)
    assert err[log.t >= 9.0].min() > 0.1
    assert np.ptp(err[log.t >= 9.0]) < 0.01              # steady, not still converging


# -- sampled-data limit -----------------------------------------------------------------------
def test_smallest_inertia_over_the_workspace(arm3):
    """lambda_min(M) of arm3: M depends on q2, q3 only; a dense grid agrees."""
    grid = np.linspace(-np.pi, np.pi, 73)
    dense = min(np.linalg.eigvalsh(arm3.mass_matrix(np.array([0.0, a, b])))[0]
                for a in grid for b in grid)
    assert smallest_inertia(arm3) <= dense + 1e-9
    assert smallest_inertia(arm3) == pytest.approx(0.615, abs=1e-6)   # arm up, folded: joint 1


def test_gains_beyond_the_sampled_data_limit_are_refused_or_clamped(arm3):
    """At 1 ms the seeds' k1 = 1000 and Theorem 2 with the printed l1^(0) = 200 at the speeds
    it produces are refused with the reason; at 50 us (k1) / 0.5 ms (l1^) accepted; clamp mode
    accepts with a warning and bounds the gain at run time."""
    robust = RobustGains(k1=1000.0)
    with pytest.raises(ValueError, match=r"sampled-data limit 1107 N m s/rad .*lambda_min\(M\) "
                                         r"= 0.615 kg m\^2 .*T = 0.001 s"):
        RobustLaw.validate_gains(robust, arm3, 1e-3)
    assert RobustLaw.validate_gains(robust, arm3, 5e-5) is None
    st = SelfTuningGains(theta_initial=PRINTED_THETA, l1_max=300.0, speed_bound=2.5)
    with pytest.raises(ValueError, match="l1_max"):
        SelfTuningLaw.validate_gains(st, arm3, 1e-3)
    assert SelfTuningLaw.validate_gains(st, arm3, 5e-4) is None
    with pytest.raises(ValueError, match="K_max \\+ gamma\\^-2 = 5004"):
        AutotuningPidLaw.validate_gains(AutotuningPidGains(K_max=[5000.0]), arm3, 1e-3)

    robust = replace(robust, limit_action="clamp")
    warning = RobustLaw.validate_gains(robust, arm3, 1e-3)
    assert "exceeds the sampled-data limit" in warning and "clamped" in warning
    law = RobustLaw(arm3, robust, 1e-3)
    law.compute(SETPOINT, np.full(3, 3.0), SETPOINT, ZERO, ZERO, ZERO)
    assert law.gain[0] == pytest.approx(law.limit.damping_max)
    tuned = AutotuningPidLaw(arm3, AutotuningPidGains(K_max=[5000.0], limit_action="clamp"), 1e-3)
    for _ in range(500):
        tuned.compute(SETPOINT - 1.0, ZERO, SETPOINT, ZERO, ZERO, tuned.effort.copy())
    np.testing.assert_allclose(tuned.gain + 4.0, tuned.limit.damping_max)


@pytest.mark.parametrize("fraction, grows", [(LIMIT_FRACTION, False), (1.05, True)])
def test_limit_is_the_stability_boundary(arm3, fraction, grows):
    """A velocity gain d = fraction x 2 lambda_min(M) / T held over T = 1 ms, at the
    configuration of lambda_min (arm up, folded): below the boundary a 0.01 rad error dies out,
    above it the error grows by |1 - d T / lambda_min| per period (a law built for 10 us, where
    the gain is accepted, run at 1 ms)."""
    dt = 1e-3
    boundary = SampledDataLimit.of(arm3, dt).damping_max / LIMIT_FRACTION
    q_fold = np.array([0.0, -np.pi / 2, np.pi])
    law = RobustLaw(arm3, RobustGains(k0=fraction * boundary), 1e-5)
    log = run(law, lambda t: (q_fold, ZERO, ZERO), 0.04, dt, q_fold + [0.01, 0.0, 0.0])
    final = abs(log.position_error[-1, 0])
    assert (final > 0.1) if grows else (final < 1e-4), final
