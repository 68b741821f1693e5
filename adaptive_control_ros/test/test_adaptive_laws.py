"""Computed-torque, direct, indirect and composite laws in closed loop with the MuJoCo plant
(in-process, 1 ms, effort held over the period), against the report's (seed 002) claims.

Every number in a docstring was measured with these settings; docs/adaptive_control.md puts them
next to the report's.
"""
from __future__ import annotations

import numpy as np
import pytest

from adaptive_control_ros.laws.adaptive import (
    ADAPTIVE_LAWS, CompositeGains, CompositeLaw, ComputedTorqueGains, ComputedTorqueLaw,
    DirectGains, DirectLaw, IndirectGains, IndirectLaw,
)
from adaptive_control_ros.estimation.estimators import GainMatrix, PredictionUpdate, spectral_norm
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.runner import run_closed_loop
from plant_sim_ros.plant import MujocoPlant
from trajectory_ros.generators import make_trajectory

DT = 1e-3
TR_TRUE = np.array([5.0, 2.5, 7.0 / 3.0])
TR_START = [0.3 - 0.75 * np.sqrt(3.0) / 2.0, np.pi / 6.0]  # report appendix C, at rest
TR_GAINS = dict(parameterisation="seed", kd=(100.0,), lam=(10.0,), a0=(3.0, 2.0, 2.0))
BGF = dict(estimator="bgf", lambda_f=10.0, lambda0=100.0, k0=10.0, k1=10.0, p0=(1.0,))
XY_TRUE = np.array([3.7e-3, 3.88e-4, 0.447, 0.154])
XY_GAINS = dict(parameterisation="seed", kd=(0.074, 0.00776), lam=(5.0,), a0=(0.0,))
XY_P0 = (1e-4, 1e-5, 1.0, 1.0)


class Recorder:
    """Wraps a law for run_closed_loop and records ||P|| and the prediction error."""

    def __init__(self, law):
        self.law, self.norms = law, []

    def __getattr__(self, name):
        return getattr(self.law, name)

    def compute(self, *args):
        u = self.law.compute(*args)
        self.norms.append(self.law.gain_matrix_norm)
        return u


_runs = {}


def tr_run(name: str, duration: float, **gains):
    """One TR-robot circle run (w = 1 rad/s), cached across tests."""
    key = ("tr", name, duration, tuple(sorted(gains.items())))
    if key not in _runs:
        law_type, gains_type = ADAPTIVE_LAWS[name]
        law = law_type(RobotModel("tr_robot"), gains_type(**{**TR_GAINS, **gains}), DT)
        plant = MujocoPlant("tr_robot", initial_position=TR_START)
        _runs[key] = run_closed_loop(plant, law, make_trajectory("tr_circle", "tr_robot"), duration)
    return _runs[key]


def xy_run(name: str, duration: float, **gains):
    key = ("xy", name, duration, tuple(sorted(gains.items())))
    if key not in _runs:
        law_type, gains_type = ADAPTIVE_LAWS[name]
        law = Recorder(law_type(RobotModel("xy_table"), gains_type(**{**XY_GAINS, **gains}), DT))
        reference = make_trajectory("xy_circle", "xy_table")
        plant = MujocoPlant("xy_table", initial_position=reference(0.0)[0])
        log = run_closed_loop(plant, law, reference, duration)
        log.extra["norms"] = np.array(law.norms if name != "direct" else [])
        _runs[key] = log
    return _runs[key]


def after(log, t: float) -> slice:
    return slice(int(round(t / DT)), None)


def at(log, t: float) -> int:
    return int(round(t / DT)) - 1


# -- TR-robot (report section 3.4.1, appendix C) ------------------------------------------------
@pytest.mark.parametrize("name", ["composite", "indirect"])
def test_tr_bgf_laws_converge_within_two_seconds(name):
    """Report: a^1 reaches 5 kg within about 2 s, the x error dies out within 1.5 s. Measured
    (k1 = 10, k0 = 10, lambda0 = 100, lambda_f = 10, P0 = I): a^(2 s) = [5.03, 2.53, 2.35] for
    both laws (all three within 2 % from 1.3 s), |x~| <= 1.3e-5 m after 1.5 s."""
    log = tr_run(name, 3.0, **BGF)
    a2 = log.parameter_estimate[at(log, 2.0)]
    assert abs(a2[0] - 5.0) < 0.02 * 5.0
    assert np.all(np.abs(a2 - TR_TRUE) < 0.02 * TR_TRUE)
    assert np.abs(log.position_error[after(log, 1.5), 0]).max() < 1e-4


def test_tr_direct_is_slower_and_oscillates_more_as_gamma_grows():
    """Report: direct adaptation converges more slowly and more oscillatory, increasingly so
    for Gamma = 100, 1000, 3000 I. Measured over 6 s: total variation of a^ 2.3, 22.9, 70.2
    (composite: 5.2); worst estimate error at 2 s 37 %, 32 %, 122 % (composite 1.2 %); |x~| after
    1.5 s 5.1e-4, 3.0e-4, 6.5e-4 m (composite 1.3e-5 m)."""
    composite = tr_run("composite", 6.0, **BGF)
    variation, worst_2s, x_error = [], [], []
    for log in [composite] + [tr_run("direct", 6.0, gamma=(g,)) for g in (100.0, 1000.0, 3000.0)]:
        a = log.parameter_estimate
        variation.append(np.abs(np.diff(a, axis=0)).sum())
        worst_2s.append((np.abs(a[at(log, 2.0)] - TR_TRUE) / TR_TRUE).max())
        x_error.append(np.abs(log.position_error[after(log, 1.5), 0]).max())
    assert variation[1] < variation[2] < variation[3]
    assert variation[0] < variation[2]
    assert min(worst_2s[1:]) > 10 * worst_2s[0]
    assert min(x_error[1:]) > 10 * x_error[0]


def test_tr_computed_torque_true_and_doubled_parameters():
    """Computed torque (report appendix H.3), |q~| over 1-2 s: true a tracks to 1.8e-6 m; 2 a
    degrades x to 1.6e-3 m but stays stable at 1 ms (the report's instability was on the real
    table; 0.5 a gives 8.1e-4 m)."""
    true = tr_run("computed_torque", 2.0, a0=tuple(TR_TRUE))
    doubled = tr_run("computed_torque", 2.0, a0=tuple(2 * TR_TRUE))
    e_true = np.abs(true.position_error[after(true, 1.0)]).max()
    e_doubled = np.abs(doubled.position_error[after(doubled, 1.0), 0]).max()
    assert e_true < 1e-4
    assert e_doubled > 100 * e_true
    assert e_doubled < 1e-2
    assert np.all(true.parameter_estimate == TR_TRUE)


# -- XY-table (report section 4.3, appendix E) ---------------------------------------------------
XY_LAWS = {
    "direct": dict(gamma=(7.5e-6, 7.5e-7, 0.5, 0.05)),
    "indirect": dict(estimator="bgf", p0=XY_P0, lambda_f=10.0, lambda0=10.0, k0=2.0, k1=10.0),
    "composite": dict(estimator="bgf", p0=XY_P0, lambda_f=10.0, lambda0=10.0, k0=2.0, k1=1.0),
}


@pytest.mark.parametrize("name", list(XY_LAWS))
def test_xy_table_laws_converge_from_zero(name):
    """From a^(0) = 0 on the 1 Hz circle, exact stick-slip friction in the plant: the estimates
    settle (change < 1 % over the last second of 5 s) near the true a (measured a^/a at 5 s:
    direct [1.00, 1.00, 0.98, 1.00], indirect [1.00, 1.01, 1.00, 0.99], composite
    [1.00, 1.01, 0.99, 0.93]) and the tracking error is below that of computed torque with the
    true a (0.15, 0.36 mm RMS, the cost of the 1 ms hold): measured x, y RMS over the last
    second 0.03/0.11, 0.13/0.18, 0.03/0.06 mm."""
    log = xy_run(name, 5.0, **XY_LAWS[name])
    ct = xy_run("computed_torque", 5.0, a0=tuple(XY_TRUE))
    a = log.parameter_estimate
    assert np.all(np.abs(a[-1] - a[at(log, 4.0)]) < 0.01 * XY_TRUE)
    assert np.all(np.abs(a[-1] - XY_TRUE) < 0.1 * XY_TRUE)
    rms = lambda lg: np.sqrt(np.mean(lg.position_error[after(lg, 4.0)] ** 2, axis=0))  # noqa: E731
    assert np.all(rms(log) < rms(ct))


@pytest.mark.parametrize("name", ["indirect", "composite"])
def test_xy_table_bgf_keeps_the_gain_bounded(name):
    """BGF keeps ||P|| <= k0 = 2 (measured max 1.85 and 1.86: the bound is active); EFLS with
    the same forgetting rate lets ||P|| grow to 36 and 40."""
    bgf = xy_run(name, 4.0, **XY_LAWS[name])
    efls = xy_run(name, 4.0, **{**XY_LAWS[name], "estimator": "efls"})
    assert bgf.extra["norms"].max() <= 2.0
    assert bgf.extra["norms"].max() > 1.5
    assert efls.extra["norms"].max() > 10.0


# -- any robot ------------------------------------------------------------------------------------
PLANAR_ARM = """<mujoco model="planar_arm">
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4"><flag contact="disable"/></option>
  <worldbody>
    <body name="link1">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.5" armature="0.05"/>
      <inertial pos="0.2 0 0" mass="2" diaginertia="0.002 0.03 0.03"/>
      <body name="link2" pos="0.4 0 0">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.2" armature="0.02"/>
        <inertial pos="0.15 0 0.01" mass="1" diaginertia="0.001 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="shoulder"/><motor joint="elbow"/></actuator>
</mujoco>"""


def test_composite_on_a_robot_none_of_the_seeds_has(tmp_path):
    """A 2-link arm under gravity with damping and armature, written here: its 9 base parameters
    from the MJCF, a^(0) = 0, the default composite gains but KD = 10 (the default 100 is refused
    for this light arm: beyond the sampled-data limit). Measured at 10 s: |q~| <= 4.0e-5 rad over
    the last second, estimates within 0.5 % of the largest parameter."""
    path = tmp_path / "planar_arm.xml"
    path.write_text(PLANAR_ARM)
    robot = RobotModel(path)
    with pytest.raises(ValueError, match="sampled-data stability"):
        CompositeLaw(robot, CompositeGains(), DT)
    law = CompositeLaw(robot, CompositeGains(kd=(10.0,)), DT)
    assert law.parameter_names[-2:] == ("viscous_shoulder", "viscous_elbow")
    true = law.regressor.model_parameters()
    w, amp = np.array([[1.0, 2.3], [1.7, 3.1]]), np.array([[0.5, 0.3], [0.6, 0.4]])

    def reference(t):
        return ((amp * np.sin(w * t)).sum(1), (amp * w * np.cos(w * t)).sum(1),
                -(amp * w * w * np.sin(w * t)).sum(1))

    log = run_closed_loop(MujocoPlant(path), law, reference, 10.0)
    assert np.abs(log.position_error[after(log, 9.0)]).max() < 1e-4
    assert np.abs(log.parameter_estimate[-1] - true).max() < 0.01 * np.abs(true).max()


# -- gains ------------------------------------------------------------------------------------
@pytest.mark.parametrize("law_type, gains, model, reason", [
    (ComputedTorqueLaw, ComputedTorqueGains(kd=(100.0, -1.0)), "tr_robot", "kd: KD must be positive"),
    (ComputedTorqueLaw, ComputedTorqueGains(kd=(1.0, 2.0, 3.0)), "tr_robot", "kd: 3 values given, 2"),
    (ComputedTorqueLaw, ComputedTorqueGains(a0=(1.0, 2.0)), "tr_robot", "a0: 2 values given, 4"),
    (ComputedTorqueLaw, ComputedTorqueGains(kd=(1e4,)), "tr_robot", "beyond the sampled-data stability"),
    (ComputedTorqueLaw, ComputedTorqueGains(parameterisation="seed"), "arm3", "no seed parameterisation"),
    (DirectLaw, DirectGains(gamma=(1.0, 2.0, 2.0, 1.0) * 4), "tr_robot", "gamma: the matrix is not symmetric"),
    (DirectLaw, DirectGains(gamma=(1.0, -1.0, 1.0, 1.0)), "tr_robot", "gamma: not positive definite"),
    (DirectLaw, DirectGains(lower=(1.0,), upper=(0.0,)), "tr_robot", "lower bound exceeds"),
    (DirectLaw, DirectGains(a0=(-1.0,), lower=(0.0,)), "tr_robot", "a0: the initial estimate lies outside"),
    (IndirectLaw, IndirectGains(p0=(20.0,), k0=10.0), "tr_robot", "k0: ||P0|| = 20 exceeds"),
    (IndirectLaw, IndirectGains(lambda0=2000.0), "tr_robot", "lambda0: lambda0 T = 2 > 1"),
    (IndirectLaw, IndirectGains(estimator="rls"), "tr_robot", "estimator: 'rls' is not one of"),
    (CompositeLaw, CompositeGains(r=(1.0, 0.0)), "tr_robot", "r: not positive definite"),
    (CompositeLaw, CompositeGains(parameterisation="seed", friction="none", kd=(0.01,)), "xy_table",
     "a3 needs the parameter coulomb_phi1, which the regressor of xy_table.xml with friction='none' lacks"),
])
def test_bad_gains_are_refused_with_the_reason(law_type, gains, model, reason):
    robot = RobotModel(model)
    pattern = reason.replace("(", r"\(").replace("|", r"\|")
    with pytest.raises(ValueError, match=pattern):
        law_type.validate_gains(gains, robot, DT)
    with pytest.raises(ValueError, match=pattern):
        law_type(robot, gains, DT)


def test_new_gains_apply_at_the_next_step_and_estimate_is_kept():
    """set_gains: KD changes the next effort by -dKD s; the estimate and P carry on; setting a0
    restarts the estimate from it."""
    robot = RobotModel("tr_robot")
    gains = CompositeGains(**TR_GAINS, **BGF)
    law, twin = CompositeLaw(robot, gains, DT), CompositeLaw(robot, gains, DT)
    args = (np.array([0.1, 0.2]), np.array([0.3, -0.1]), np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2))
    for _ in range(3):
        law.compute(*args)
        twin.compute(*args)
    estimate = law._a.copy()
    law.set_gains(CompositeGains(**{**TR_GAINS, **BGF, "kd": (150.0, 100.0)}))
    u, u_twin = law.compute(*args).copy(), twin.compute(*args).copy()
    assert np.allclose(u - u_twin, [-50.0 * law.sliding_variable[0], 0.0])
    assert np.all(law.parameter_estimate == estimate)
    law.set_gains(CompositeGains(**{**TR_GAINS, **BGF, "a0": (4.0, 2.0, 2.0)}))
    law.compute(*args)
    assert np.all(law.parameter_estimate == [4.0, 2.0, 2.0])
    with pytest.raises(ValueError, match="fix the regressor"):
        law.set_gains(CompositeGains(**{**BGF, "parameterisation": "base"}))


def test_projection_keeps_the_estimate_within_bounds():
    """With bounds [4.9, 5.1] x [2, 3] x [2, 2.5] the direct law's estimate (Gamma = 3000, which
    overshoots to 8.7 unbounded) stays inside them."""
    log = tr_run("direct", 2.0, gamma=(3000.0,), lower=(4.9, 2.0, 2.0), upper=(5.1, 3.0, 2.5), a0=(5.0, 2.5, 2.3))
    a = log.parameter_estimate
    assert np.all(a >= [4.9, 2.0, 2.0]) and np.all(a <= [5.1, 3.0, 2.5])
    assert a[:, 0].max() == pytest.approx(5.1)


# -- estimators ----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["sls", "efls", "bgf"])
def test_gain_matrix_stays_symmetric_positive_definite(kind):
    """20000 periods of random, often rank-deficient W (2 x 5): P stays symmetric positive
    definite; SLS equals the batch information P^-1 = P0^-1 + T sum W^T W; BGF ||P|| <= k0."""
    rng = np.random.default_rng(5)
    P0 = np.diag([1.0, 0.5, 2.0, 1.0, 0.1])
    gm = GainMatrix(kind, P0, DT, forgetting=100.0, k0=3.0)
    information = np.linalg.inv(P0)
    for k in range(20000):
        W = rng.normal(size=(2, 5)) * rng.choice([0.0, 1.0, 30.0], size=(1, 5))
        gm.step(W, gm.P @ W.T)
        information += DT * W.T @ W
        if k % 1000 == 0:
            assert np.all(gm.P == gm.P.T)
            assert np.linalg.eigvalsh(gm.P)[0] > 0
            if kind == "bgf":
                assert gm.norm <= 3.0 * (1 + 1e-12)
    if kind == "sls":
        assert np.allclose(gm.P, np.linalg.inv(information), rtol=1e-6, atol=1e-12)
    assert gm.norm == pytest.approx(spectral_norm(gm.P))


def test_bgf_reaches_but_never_exceeds_k0_without_excitation():
    """W = 0: BGF forgets at up to lambda0 until ||P|| = k0 and stops there; EFLS grows on."""
    bgf = GainMatrix("bgf", np.eye(3), DT, forgetting=100.0, k0=5.0)
    efls = GainMatrix("efls", np.eye(3), DT, forgetting=100.0)
    for _ in range(200):
        bgf.step(np.zeros((1, 3)), np.zeros((3, 1)))
        efls.step(np.zeros((1, 3)), np.zeros((3, 1)))
    assert 4.99 < bgf.norm <= 5.0
    assert efls.norm == pytest.approx(np.exp(100.0 * 200 * DT))


def test_prediction_update_is_recursive_least_squares():
    """k1 = 1, R = I, SLS: a+ = a - T P+ W^T (W a - y), the exact sampled RLS, and stable for a
    gain where forward Euler diverges (k1 T ||P W^T W|| = 50)."""
    rng = np.random.default_rng(2)
    P, W, a, y = np.eye(3), rng.normal(size=(2, 3)), rng.normal(size=3), rng.normal(size=2)
    a_next = a.copy()
    PredictionUpdate(2, 3)(a_next, P @ W.T, DT * np.eye(2), W, y)
    P_next = np.linalg.inv(np.linalg.inv(P) + DT * W.T @ W)
    assert np.allclose(a_next, a - DT * P_next @ W.T @ (W @ a - y))
    true = rng.normal(size=3)
    W = 100.0 * np.eye(3)[:2]
    a = np.zeros(3)
    for _ in range(50):
        PredictionUpdate(2, 3)(a, 5.0 * W.T, DT * np.eye(2), W, W @ true)
    assert np.allclose(a[:2], true[:2], atol=1e-9)
