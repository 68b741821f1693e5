"""The compiled kernels of the law step against their textbook forms: ||P|| against LAPACK
dsyev, the in-place a^ update (PredictionUpdate) and the P update (GainMatrix.step) against the
matrix-inversion-lemma formulas of estimators.py, the y filter of FilteredRegressor against
y+ = mu y + c u, and the passive columns against the regressor's definition (no ROS)."""
import math

import numpy as np
import pytest
from scipy.linalg import lapack

from adaptive_control_ros.estimation.estimators import GainMatrix, PredictionUpdate, spectral_norm
from adaptive_control_ros.model.regressor import FilteredRegressor, Regressor
from adaptive_control_ros.model.robot_model import RobotModel


def _spd(rng, p, spread=1.0):
    A = rng.normal(size=(p, p))
    return A @ A.T * spread + 1e-3 * np.eye(p)


@pytest.mark.parametrize("p", [1, 3, 16])
def test_spectral_norm_is_dsyev_largest_eigenvalue(p):
    rng = np.random.default_rng(p)
    for _ in range(50):
        P = _spd(rng, p, spread=10.0 ** rng.uniform(-6, 3))
        exact = lapack.dsyev(P, compute_v=0)[0][-1]
        assert abs(spectral_norm(P) - exact) <= 1e-13 * exact


def test_prediction_update_in_place_matches_the_formula():
    rng = np.random.default_rng(1)
    n, p = 3, 16
    P, W = _spd(rng, p), rng.normal(size=(n, p))
    hR = 1e-2 * _spd(rng, n)
    a, y, drift = rng.normal(size=p), rng.normal(size=n), rng.normal(size=p)
    U = P @ W.T @ hR
    b = a - drift + U @ y
    expected = np.linalg.solve(np.eye(p) + U @ W, b)  # (I + U W) a+ = b
    in_place = a - drift
    PredictionUpdate(n, p)(in_place, P @ W.T, hR, W, y)
    assert np.allclose(in_place, expected, rtol=0, atol=1e-12)
    strided = np.zeros(2 * p)
    strided[::2] = a - drift
    PredictionUpdate(n, p)(strided[::2], P @ W.T, hR, W, y)  # a view is updated in place
    assert np.allclose(strided[::2], expected, rtol=0, atol=1e-12) and not strided[1::2].any()


@pytest.mark.parametrize("kind", ["sls", "efls", "bgf"])
def test_gain_matrix_step_matches_the_inversion_lemma(kind):
    rng = np.random.default_rng(2)
    n, p, dt = 3, 16, 1e-3
    gm = GainMatrix(kind, _spd(rng, p, 0.1), dt, forgetting=100.0, k0=1e3)
    for _ in range(20):
        W = rng.normal(size=(n, p))
        P = gm.P.copy()
        lam = {"sls": 0.0, "efls": 100.0, "bgf": max(0.0, 100.0 * (1 - gm.norm / 1e3))}[kind]
        mu, c = (math.exp(-lam * dt), -math.expm1(-lam * dt) / lam) if lam > 0 else (1.0, dt)
        expected = (P - P @ W.T @ np.linalg.solve(mu / c * np.eye(n) + W @ P @ W.T, W @ P)) / mu
        gm.step(W, P @ W.T)
        assert np.array_equal(gm.P, gm.P.T)
        assert np.allclose(gm.P, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
        assert gm.norm == pytest.approx(lapack.dsyev(gm.P, compute_v=0)[0][-1], rel=1e-13)


def test_filtered_effort_is_the_zero_order_hold():
    rng = np.random.default_rng(3)
    n, p, lambda_f, dt = 2, 3, 10.0, 1e-3
    f = FilteredRegressor(n, p, lambda_f, dt)
    mu, c = math.exp(-lambda_f * dt), -math.expm1(-lambda_f * dt)
    y = np.zeros(n)
    for k in range(30):
        u = rng.normal(size=n)
        _, y_filter = f.update(rng.normal(size=(n, p)), rng.normal(size=(n, p)), u)
        if k > 0:
            y = mu * y + c * u
        assert np.allclose(y_filter, y, rtol=0, atol=1e-14)


@pytest.mark.parametrize("model, friction", [("arm3", "model"), ("xy_table", "viscous+coulomb"),
                                             ("tr_robot", "viscous")])
def test_passive_columns(model, friction):
    robot = RobotModel(model, check=False)
    standard = Regressor(robot, friction).standard
    cols, n, names = standard.columns, robot.n, standard.columns.names
    rng = np.random.default_rng(4)
    q, dq, dq_r, ddq_r = rng.normal(size=(4, n))
    Y, Yp, Yg = (M.copy() for M in standard.all(q, dq, dq_r, ddq_r))
    Y_sl = standard.slotine_li(q, dq, dq_r, ddq_r)
    for kind, joints, source, second in (("armature", cols.armature, ddq_r, Yp),
                                         ("viscous", cols.viscous, dq, Yg),
                                         ("coulomb", cols.coulomb, np.sign(dq), Yg)):
        for j in joints:
            col = names.index(f"{kind}_{robot.joint_names[j]}")
            column = np.zeros(n)
            column[j] = source[j]
            assert np.array_equal(Y[:, col], column) and np.array_equal(Y_sl[:, col], column)
            column[j] = dq[j] if kind == "armature" else source[j]
            assert np.array_equal(second[:, col], column)
