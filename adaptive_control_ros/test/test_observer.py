"""The per-joint Kalman observer (report appendix F) on the XY-table plant with the report's
encoder noise and quantisation, and its gain computations."""
import numpy as np
import pytest

from adaptive_control_ros.estimation.observer import (
    EstimatedParameters,
    JointObserver,
    error_poles,
    pole_placement_gain,
    riccati_gain,
)
from plant_sim_ros.plant import MujocoPlant

T = 0.005  # report: sample time of the experiments
RX = 0.01  # m per rad: x = rx phi1, y = ry phi3
NOISE_STD = np.sqrt([3.5e-11, 8.4e-11]) / RX  # report F: R_x, R_y in m^2, here in rad
RESOLUTION = 2 * np.pi / 4000  # a 1000-line encoder read in quadrature (the report gives none)
MEASUREMENT_VARIANCE = NOISE_STD**2 + RESOLUTION**2 / 12  # noise plus uniform quantisation
POLE = -37.27 + 37.27j  # report F
TRUE_INERTIA, TRUE_FRICTION = np.array([3.7e-3, 3.88e-4]), np.array([0.447, 0.154])
# The report's nominal a = [40, 4, 50, 15] (kg, kg, N, N at the end effector) in joint units:
# a_joint = a rx^2, f_joint = f rx.
NOMINAL_INERTIA, NOMINAL_FRICTION = np.array([40, 4]) * RX**2, np.array([50, 15]) * RX
OMEGA = 0.5 * np.pi  # report 5.3: experiments on the circle R = 0.25 m at 0.5 pi rad/s


def circle(t):
    """x_d = 0.5 - 0.25 cos wt, y_d = 0.5 + 0.25 sin wt (m) as belt-wheel angles (rad)."""
    c, s = np.cos(OMEGA * t), np.sin(OMEGA * t)
    r = 0.25 / RX
    return (
        np.array([0.5 / RX - r * c, 0.5 / RX + r * s]),
        np.array([r * OMEGA * s, r * OMEGA * c]),
        np.array([r * OMEGA**2 * c, -r * OMEGA**2 * s]),
    )


def track(observer, duration=8.0, noisy=True, discard=0.5):
    """Drive the table around the circle (feedforward of the nominal model plus PD on the true
    state, so the observer only watches) and log true state, measurement, estimate and
    prediction; the first ``discard`` seconds (observer transient) are left out."""
    q0, dq0, _ = circle(0.0)
    plant = MujocoPlant(
        "xy_table", control_period=T, physics_dt=0.001, initial_position=q0,
        initial_velocity=dq0,
        position_noise_std=NOISE_STD if noisy else None,
        encoder_resolution=[RESOLUTION] * 2 if noisy else None,
    )
    steps = int(round(duration / T))
    log = {k: np.zeros((steps, 2)) for k in ("q", "dq", "y", "q_hat", "dq_hat", "q_pred")}
    for k in range(steps):
        y = plant.measured_position()
        q_hat, dq_hat = observer.update(y, plant.applied_effort)
        log["q"][k], log["dq"][k], log["y"][k] = plant.position, plant.velocity, y
        log["q_hat"][k], log["dq_hat"][k] = q_hat, dq_hat
        log["q_pred"][k] = observer.predicted_position
        q_d, dq_d, ddq_d = circle(plant.time)
        e, de = plant.position - q_d, plant.velocity - dq_d
        plant.step(NOMINAL_INERTIA * (ddq_d - 40 * de - 400 * e) + NOMINAL_FRICTION * np.sign(dq_d))
    first = int(round(discard / T))
    return {k: v[first:] for k, v in log.items()}


def rms(e):
    return np.sqrt(np.mean(e**2, axis=0))


def velocity_factor(log):
    """RMS error of (y_k - y_{k-1}) / T over RMS error of the observer's velocity, per joint."""
    finite_difference = np.diff(log["y"], axis=0) / T
    return rms(finite_difference - log["dq"][1:]) / rms(log["dq_hat"][1:] - log["dq"][1:])


# -- gains -------------------------------------------------------------------------------------
def test_riccati_gain_matches_the_iterated_riccati_recursion():
    r, q = MEASUREMENT_VARIANCE, np.array([300.0, 5.0])
    M = riccati_gain(T, r, q)
    A, G, C = np.array([[1, T], [0, 1]]), np.array([T * T / 2, T]), np.array([1.0, 0.0])
    for i in range(2):
        P = np.eye(2)
        for _ in range(20000):  # P_{k+1|k} = A (P - P C'C P / (C P C' + r)) A' + q G G'
            K = P @ C / (C @ P @ C + r[i])
            P = A @ (P - np.outer(K, C @ P)) @ A.T + q[i] * np.outer(G, G)
        np.testing.assert_allclose(M[i], P @ C / (C @ P @ C + r[i]), rtol=1e-9)


def test_pole_placement_puts_the_error_poles_at_exp_sT():
    M = pole_placement_gain(T, [POLE.real] * 2, [POLE.imag] * 2)
    z = np.exp(POLE * T)
    for poles in error_poles(T, M):
        np.testing.assert_allclose(sorted(poles, key=np.imag), [z.conjugate(), z], rtol=1e-12)
    # the report's continuous gain K = 1e3 [0.0745, 2.7775] per axis has these poles
    report_poles = np.roots([1.0, 74.5, 2777.5])
    np.testing.assert_allclose(sorted(report_poles, key=np.imag), [POLE.conjugate(), POLE], rtol=1e-3)
    # ...but the sampled gain differs from T K by 17 % at w T = 0.26
    np.testing.assert_allclose(M[0] / T, [62.23, 2305.8], rtol=1e-3)


def test_report_poles_are_the_kalman_poles_of_q_over_r_w0_to_the_4():
    """Continuous Kalman of a double integrator: poles w0 (-1 +- i)/sqrt(2), w0^4 = q/r; the
    report's poles give w0 = 52.7 rad/s. The sampled DARE at that q/r lands within 0.3 %."""
    w0 = abs(POLE)
    M = riccati_gain(T, MEASUREMENT_VARIANCE, MEASUREMENT_VARIANCE * w0**4)
    z = np.exp(POLE * T)
    for poles in error_poles(T, M):
        np.testing.assert_allclose(sorted(poles, key=np.imag), [z.conjugate(), z], rtol=3e-3)


@pytest.mark.parametrize(
    "make, reason",
    [
        (lambda: pole_placement_gain(T, [10.0], [5.0]), "stable"),
        (lambda: pole_placement_gain(T, [-10.0], [np.pi / T]), "aliases"),
        (lambda: pole_placement_gain(T, [-10.0, -10.0], [1.0, 1.0, 1.0]), "3 values given, 2 expected"),
        (lambda: riccati_gain(T, [1e-7, -1e-7], [1.0, 1.0]), "> 0"),
        (lambda: riccati_gain(T, [1e-7], [0.0]), "> 0"),
        (lambda: riccati_gain(0.0, [1e-7], [1.0]), "period"),
        (lambda: JointObserver(T, np.array([[2.5, 1.0]]), [1.0]), "unstable"),
        (lambda: JointObserver(T, np.array([[0.3, 10.0]]), [0.0]), "inertia"),
        (lambda: JointObserver(T, np.array([[0.3, 10.0]]), [1.0], [-1.0]), "friction"),
        (lambda: JointObserver(T, np.zeros((2, 2)) + [0.3, 10.0], [1.0]), "1 x 2"),
    ],
)
def test_bad_settings_are_refused_with_the_reason(make, reason):
    with pytest.raises(ValueError, match=reason):
        make()


# -- on the plant ------------------------------------------------------------------------------
def report_observer(inertia, friction):
    return JointObserver(T, pole_placement_gain(T, [POLE.real] * 2, [POLE.imag] * 2), inertia, friction)


def test_model_integration_with_friction_reversals_is_exact_without_noise():
    """Noise-free, the MJCF's a and f and the report's poles: velocity RMS error 1.0e-3 and
    1.2e-3 rad/s against 39 rad/s of peak speed, velocity reversals included."""
    log = track(report_observer(TRUE_INERTIA, TRUE_FRICTION), noisy=False)
    assert np.all(rms(log["dq_hat"] - log["dq"]) < 3e-3)


def test_velocity_estimate_beats_the_finite_difference_with_the_plants_model():
    """The MJCF's a, f (what an adaptive law converges to) and the report's poles: about 20x
    smaller velocity error than (y_k - y_{k-1}) / T (measured 19.9 and 19.3)."""
    factor = velocity_factor(track(report_observer(TRUE_INERTIA, TRUE_FRICTION)))
    assert np.all(factor > 12), factor


def test_with_the_reports_nominal_model_its_poles_lose_on_x_and_a_riccati_gain_wins():
    """The report's nominal a (8 % and 12 % off on x) biases the velocity at the report's poles
    (q/r of 7.8e6 s^-4 trusts the model): factor 0.72 on phi1, 1.23 on phi3. The DARE with
    q = 300 (rad/s^2)^2, about the nominal model's acceleration error squared, wins by 2.1
    and 2.9."""
    poles = velocity_factor(track(report_observer(NOMINAL_INERTIA, NOMINAL_FRICTION)))
    assert poles[0] < 1.0 < poles[1] < 1.5, poles
    riccati = JointObserver(T, riccati_gain(T, MEASUREMENT_VARIANCE, [300.0] * 2), NOMINAL_INERTIA, NOMINAL_FRICTION)
    factor = velocity_factor(track(riccati))
    assert np.all(factor > 1.8), factor


def test_one_sample_ahead_prediction_beats_holding_the_last_measurement():
    """q_{k|k-1} from y_{k-1} and the effort against y_{k-1} as the guess of q_k: 4.2e-4 and
    5.5e-4 rad against 0.14 rad (factor 340 and 250), and better than y_k itself (7.4e-4
    and 1.0e-3 rad of noise and quantisation)."""
    log = track(report_observer(TRUE_INERTIA, TRUE_FRICTION))
    q = log["q"][1:]
    prediction, hold = rms(log["q_pred"][1:] - q), rms(log["y"][:-1] - q)
    assert np.all(hold / prediction > 150), hold / prediction
    assert np.all(prediction < rms(log["y"][1:] - q)), prediction


# -- options -----------------------------------------------------------------------------------
def test_estimated_parameters_are_read_every_sample_and_floored():
    a_hat = np.zeros(4)
    estimated = EstimatedParameters(lambda: a_hat, [0, 1], [2, 3], min_inertia=NOMINAL_INERTIA / 10)
    observer = JointObserver(T, pole_placement_gain(T, [-37.27] * 2, [37.27] * 2), NOMINAL_INERTIA, estimated=estimated)
    observer.update(np.zeros(2), np.zeros(2))
    observer.update(np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(observer.inertia, NOMINAL_INERTIA / 10)  # a^ = 0 held at the floor
    a_hat[:] = [3.7e-3, 3.88e-4, -0.1, 0.154]
    observer.update(np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(observer.inertia, TRUE_INERTIA)
    np.testing.assert_array_equal(observer.friction, [0.0, 0.154])
    # and the estimated model predicts as the nominal one with the same values
    a_hat[2] = 0.447
    nominal = report_observer(TRUE_INERTIA, TRUE_FRICTION)
    u = np.array([0.8, -0.3])
    for obs in (observer, nominal):
        obs.reset()
        obs.update(np.array([1.0, 2.0]), u)
        obs.update(np.array([1.0, 2.0]), u)
    np.testing.assert_allclose(observer.predicted_velocity, nominal.predicted_velocity)
    assert np.all(np.abs(nominal.predicted_velocity) > 0)


def test_measured_velocity_is_trusted_when_given_and_reset_restarts():
    observer = report_observer(TRUE_INERTIA, TRUE_FRICTION)
    q, dq = observer.update(np.array([1.0, 2.0]), np.zeros(2))
    np.testing.assert_array_equal(q, [1.0, 2.0])
    np.testing.assert_array_equal(dq, [0.0, 0.0])
    _, dq = observer.update(np.array([1.1, 2.0]), np.array([1.0, 0.0]), dq_measured=np.array([3.0, -4.0]))
    np.testing.assert_array_equal(dq, [3.0, -4.0])
    observer.reset()
    q, dq = observer.update(np.array([5.0, 6.0]), np.zeros(2))
    np.testing.assert_array_equal(np.r_[q, dq], [5.0, 6.0, 0.0, 0.0])
