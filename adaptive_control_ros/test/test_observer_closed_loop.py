"""The report's XY-table experiment in-process (runner.run_closed_loop): each adaptive law fed
by the observer (report appendix F, constant model) against the same law fed by the true
state; encoder noise and quantisation on, 5 ms. Numbers: docs/observer.md."""
import numpy as np
import pytest

from adaptive_control_ros.laws.adaptive import ADAPTIVE_LAWS
from adaptive_control_ros.estimation.observer import EstimatedParameters, JointObserver, pole_placement_gain
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.runner import run_closed_loop
from plant_sim_ros.plant import MujocoPlant

T, RX, OMEGA = 0.005, 0.01, 0.5 * np.pi  # report 5.3: 5 ms, circle R = 0.25 m at 0.5 pi rad/s
NOISE_STD = np.sqrt([3.5e-11, 8.4e-11]) / RX  # report F, in rad
RESOLUTION = 2 * np.pi / 4000  # as test_observer.py
NOMINAL = np.array([40 * RX**2, 4 * RX**2, 50 * RX, 15 * RX])  # report's nominal a, joint units
DURATION, SETTLE = 8.0, 1.0


def circle(t):
    c, s, r = np.cos(OMEGA * t), np.sin(OMEGA * t), 0.25 / RX
    return (np.array([0.5 / RX - r * c, 0.5 / RX + r * s]), np.array([r * OMEGA * s, r * OMEGA * c]),
            np.array([r * OMEGA**2 * c, -r * OMEGA**2 * s]))


@pytest.fixture(scope="module")
def model():
    return RobotModel("xy_table")


def make_law(model, name, scale):
    """Report 5.3 / G: KD = diag(6000, 3600), Lambda = 18 I, i.e. poles at -18 with the nominal
    a (KD = 18 a_nom in joint units); situation 2: a^(0) = a_nom / 2; EFLS for indirect and
    composite (report 5.3). The printed Gamma and P(0) are illegible: Gamma = P(0) =
    scale diag(a_nom^2), lambda0 = 0.1, k1 = 1, lambda_f = 10, R = I."""
    law_type, gains_type = ADAPTIVE_LAWS[name]
    common = dict(kd=tuple(18 * NOMINAL[:2]), lam=(18.0,), a0=tuple(NOMINAL / 2), parameterisation="seed")
    adaptation = tuple(scale * NOMINAL**2)
    if name == "direct":
        gains = gains_type(gamma=adaptation, **common)
    else:
        gains = gains_type(estimator="efls", p0=adaptation, lambda0=0.1, k1=1.0, lambda_f=10.0, k0=1e9, **common)
    return law_type(model, gains, T)


def tracking_error(model, name, scale, observer_model=None, effort_limit=None):
    """RMS end-effector error |(x, y) - (x_d, y_d)| over [SETTLE, DURATION] s, in m.
    ``observer_model``: None (true state), "nominal" or "estimated"."""
    law = make_law(model, name, scale)
    q0, dq0, _ = circle(0.0)
    plant = MujocoPlant("xy_table", control_period=T, physics_dt=0.001, initial_position=q0,
                        initial_velocity=dq0, position_noise_std=NOISE_STD, encoder_resolution=[RESOLUTION] * 2,
                        effort_limit=effort_limit)
    observer = None
    if observer_model is not None:
        estimated = None
        if observer_model == "estimated":
            estimated = EstimatedParameters(lambda: law.parameter_estimate, [0, 1], [2, 3], NOMINAL[:2] / 10)
        observer = JointObserver(T, pole_placement_gain(T, [-37.27] * 2, [37.27] * 2), NOMINAL[:2], NOMINAL[2:],
                                 estimated=estimated)
    log = run_closed_loop(plant, law, circle, DURATION, observer=observer)
    e = log.position_error[int(SETTLE / T):] * RX
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


LAWS = ("direct", "indirect", "composite")


@pytest.fixture(scope="module")
def errors(model):
    return {(name, scale, obs): tracking_error(model, name, scale, obs)
            for name in LAWS for scale in (1.0, 100.0) for obs in (None, "nominal")}


def test_each_law_with_the_observer_stays_within_5x_of_its_true_state_error(errors):
    """Measured observer / true-state ratios (scale 1; 100): direct 0.33; 4.2, indirect 1.03;
    0.82, composite 0.33; 4.1. Below 1 where the true velocity, exactly 0 while a wheel sticks,
    leaves sign(q') in the regressor at 0 at each reversal; above 1 where the fast adaptation
    feeds on the observer's model error."""
    for name in LAWS:
        for scale in (1.0, 100.0):
            true, observed = errors[name, scale, None], errors[name, scale, "nominal"]
            assert np.isfinite(observed) and observed < 5 * true, (name, scale, observed, true)


def test_ranking_depends_on_the_adaptation_gains(errors):
    """Measured (mm, true state / observer): scale 1: composite 1.27 / 0.42, direct 1.34 /
    0.45, indirect 5.4 / 5.6; scale 100: direct 0.12 / 0.49, composite 0.34 / 1.37, indirect
    1.8 / 1.5. The report's experiments ranked indirect ~ composite ahead of direct."""
    for obs in (None, "nominal"):
        low = {name: errors[name, 1.0, obs] for name in LAWS}
        assert low["indirect"] > 3 * max(low["direct"], low["composite"]), low
        assert abs(low["composite"] / low["direct"] - 1) < 0.15, low  # a tie
        high = {name: errors[name, 100.0, obs] for name in LAWS}
        assert high["direct"] < high["composite"] < 1.5 * high["indirect"], high
    assert errors["direct", 100.0, None] < errors["composite", 100.0, None] / 2


def test_observer_on_the_estimated_parameters_runs_away_with_fast_direct_adaptation(model):
    """The report's adaptive observer (B from a^) with direct Gamma = 100 diag(a_nom^2): the
    estimate and the observer's model feed each other (unbounded without a limit; here the
    effort saturates at about 3x the nominal peak, a^ ends 600 to 3300 times off): 41 mm RMS
    where the constant model tracks to 0.57 mm (72x): why the report kept B constant."""
    limit = [2.0, 0.5]  # N m
    estimated = tracking_error(model, "direct", 100.0, "estimated", limit)
    assert estimated > 30 * tracking_error(model, "direct", 100.0, "nominal", limit)
