"""The compiled (numba) kernels of issue 14 against their textbook forms, and their start-up:
||P|| against LAPACK dsyev (random, clustered and equal eigenvalues), the in-place Cholesky
factorisation against numpy's, the Slotine-Li errors and
effort, the PID family's steps against their equations, ``warm_up`` leaving a law as it was and
compiling every kernel of its step, and a new process loading the kernels from the on-disk cache
instead of compiling them, and a control step that allocates nothing in its kernels (no ROS)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import lapack

from adaptive_control_ros.build import build_law
from adaptive_control_ros.estimation.cholesky import cholesky_lower
from adaptive_control_ros.estimation.top_eigenvalue import (eigen_work_size, largest_eigenvalue,
                                                            largest_eigenvalue_near)
from adaptive_control_ros.laws import kernels
from adaptive_control_ros.model import kernels as model_kernels


def _eig(P):
    return largest_eigenvalue(P, np.empty(eigen_work_size(P.shape[0])))


def _clustered(rng, p: int) -> np.ndarray:
    """A random symmetric p x p matrix with a cluster of eigenvalues at the top (gaps down to
    1e-16 relative) and the lower half spread below it."""
    Q, _ = np.linalg.qr(rng.normal(size=(p, p)))
    ev = np.full(p, rng.uniform(0.1, 10.0))
    ev[: rng.integers(0, p) + 1] *= 1.0 - 10.0 ** rng.uniform(-16, -1)  # a cluster at the top
    ev[: p // 2] *= rng.uniform(0, 1)
    P = (Q * ev) @ Q.T
    return (P + P.T) / 2


@pytest.mark.parametrize("p", [1, 7, 36, 50])
def test_cholesky_in_place_is_numpys_factor_and_refuses_what_is_not_positive_definite(p):
    """The lower triangle becomes numpy's L (A = L L^T), the upper one stays as it was; a
    matrix with an eigenvalue at -1e-12 of its scale, or a NaN, is refused. ``sigma I - P``
    with sigma 1e-12 above ||P|| factorises and 1e-12 below it does not: the certificate of
    the tracked ||P||."""
    rng = np.random.default_rng(p)
    Q, _ = np.linalg.qr(rng.normal(size=(p, p)))
    ev = rng.uniform(0.1, 1.0, p)
    A = (Q * ev) @ Q.T
    A = (A + A.T) / 2
    work = A.copy()
    work[np.triu_indices(p, 1)] = 7.0  # the upper triangle is not read, and left as it was
    assert cholesky_lower(work)
    L = np.linalg.cholesky(A)
    assert np.abs(np.tril(work) - L).max() <= 1e-14
    assert np.all(work[np.triu_indices(p, 1)] == 7.0)
    top = ev.max()
    for shift, factorises in ((top * (1 + 1e-12), True), (top * (1 - 1e-12), False)):
        assert cholesky_lower(shift * np.eye(p) - A) is factorises
    for entry in (np.nan, np.inf):
        for i, j in ((p - 1, p - 1), (p - 1, 0)):
            bad = A.copy()
            bad[i, j] = bad[j, i] = entry
            assert not cholesky_lower(bad)
    assert not cholesky_lower(-A)


@pytest.mark.parametrize("p", [1, 2, 3, 16])
def test_largest_eigenvalue_is_dsyevs_with_clusters(p):
    rng = np.random.default_rng(p)
    for _ in range(40):
        P = _clustered(rng, p)
        exact = lapack.dsyev(P, compute_v=0)[0][-1]
        assert abs(_eig(P) - exact) <= 1e-14 * exact
    assert _eig(3.0 * np.eye(p)) == 3.0


@pytest.mark.parametrize("p", [2, 16, 36, 50])
def test_largest_eigenvalue_near_a_guess_is_the_same(p):
    """The gain matrix update's ||P|| from the guess ||P_old|| / mu (issue 25): dsyev's to
    1e-14 and the guess-free kernel's to 8 ulps, for guesses just above (the update's case),
    equal, far above, below and wrong by far (then Laguerre's bracket as without a guess)."""
    rng = np.random.default_rng(100 + p)
    work = np.empty(eigen_work_size(p))
    for _ in range(30):
        P = _clustered(rng, p)
        exact = lapack.dsyev(P, compute_v=0)[0][-1]
        plain = largest_eigenvalue(P, work)
        for factor in (1.0 + 1e-9, 1.0 + 1e-14, 1.0, 1.5, 1.0 - 1e-6, 1e-3):
            near = largest_eigenvalue_near(P, work, factor * exact)
            assert abs(near - exact) <= 1e-14 * exact
            assert abs(near - plain) <= 8 * np.spacing(exact)


def test_slotine_li_errors_and_effort_are_their_equations():
    rng = np.random.default_rng(1)
    n, p = 3, 5
    q, dq, q_d, dq_d, ddq_d, lam = rng.normal(size=(6, n))
    s, dq_r, ddq_r = np.zeros(n), np.zeros(n), np.zeros(n)
    kernels.slotine_li_errors(q, dq, q_d, dq_d, ddq_d, lam, s, dq_r, ddq_r)
    assert np.allclose(s, dq - dq_d + lam * (q - q_d), rtol=0, atol=1e-15)
    assert np.allclose(dq_r, dq_d - lam * (q - q_d), rtol=0, atol=1e-15)
    assert np.allclose(ddq_r, ddq_d - lam * (dq - dq_d), rtol=0, atol=1e-15)
    Y, a, kd = rng.normal(size=(n, p)), rng.normal(size=p), rng.uniform(1, 2, n)
    estimate, tau = np.zeros(p), np.zeros(n)
    kernels.slotine_li_effort(Y, a, -kd, s, estimate, tau)
    assert np.allclose(tau, Y @ a - kd * s, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(estimate, a)


def test_pid_family_steps_are_their_equations():
    rng = np.random.default_rng(2)
    n, dt = 3, 1e-3
    q, dq, q_d, dq_d = rng.normal(size=(4, n))
    Kp, KI, limit = np.full(n, 20.0), np.full(n, 100.0), np.array([0.5, np.inf, 0.5])
    u = np.array([1.0, 1.0, -0.1])  # joint 0 beyond its limit (frozen where e pushes further)
    integral, s, gain = np.full(n, 0.01), np.zeros(n), np.full(n, 0.1)
    e = q_d - q
    frozen = (u - np.clip(u, -limit, limit)) * e > 0
    expected_integral = np.clip(0.01 + np.where(frozen, 0.0, e * dt), -1.0, 1.0)
    expected_s = dq_d - dq + Kp * e + KI * expected_integral
    tuning = np.full(n, 3000.0) * dt
    expected_gain = np.minimum(gain + np.where(np.abs(expected_s) > 0.1, tuning * expected_s ** 2, 0), 5.0)
    kernels.pid_step(q, dq, q_d, dq_d, limit, dt, Kp, KI, np.full(n, -1.0), np.full(n, 1.0), 4.0,
                     gain, np.full(n, 5.0), tuning, np.full(n, 0.1), integral, s, u)
    assert np.allclose(integral, expected_integral, rtol=0, atol=1e-15)
    assert np.allclose(s, expected_s, rtol=0, atol=1e-12)
    assert np.allclose(gain, expected_gain, rtol=0, atol=1e-12)
    assert np.allclose(u, (expected_gain + 4.0) * expected_s, rtol=0, atol=1e-12)
    e2, u = np.zeros(n), np.zeros(n)
    d = kernels.robust_step(q, dq, q_d, dq_d, 1000.0, 10.0, 2.0, 1e9, e2, u)
    assert d == pytest.approx(10.0 + 2.0 * (dq @ dq + dq_d @ dq_d), rel=1e-15)
    assert np.allclose(u, -d * (dq - dq_d + 1000.0 * (q - q_d)), rtol=1e-14, atol=0)
    K, rate, theta, z = np.full(n, 5.0), np.full(n, 1.0), rng.normal(size=n), np.zeros(n)
    theta0, w = theta.copy(), 1.0 + dq @ dq
    l1 = kernels.self_tuning_step(q, dq, q_d, K, rate * dt, dt, 200.0, 220.0, 1e9, z, theta, u)
    z_expected = dq + K * (q - q_d)
    assert np.allclose(u, -200.0 * w * z_expected + theta0, rtol=0, atol=1e-11)
    assert np.allclose(theta, theta0 - dt * z_expected, rtol=0, atol=1e-15)
    assert l1 == pytest.approx(min(200.0 + dt * w * (z_expected @ z_expected), 220.0), rel=1e-15)


def test_filter_step_starts_at_rest_then_holds_the_effort():
    n, p, lam, dt = 2, 3, 10.0, 1e-3
    mu, c = np.exp(-lam * dt), -np.expm1(-lam * dt)
    b = (c - mu * lam * dt) / (lam * dt)
    Yp, Yg, u = np.ones((n, p)), 2 * np.ones((n, p)), np.array([1.0, -2.0])
    Z, X, y, W = np.zeros((n, p)), np.zeros((n, p)), np.zeros(n), np.zeros((n, p))
    model_kernels.filter_step(Yp, Yg, u, lam, mu, b, c, False, Z, X, y, W)
    assert not W.any() and not y.any()
    model_kernels.filter_step(Yp, Yg, u, lam, mu, b, c, True, Z, X, y, W)
    np.testing.assert_allclose(y, c * u, rtol=1e-15)
    np.testing.assert_allclose(W, lam * Yp + (mu * -lam * Yp + b * (Yg - lam * Yp)
                                              + (c - b) * (Yg - lam * Yp)), rtol=1e-14)


@pytest.mark.parametrize("values", [{"controller": "composite", "model": "tr_robot"},
                                    {"controller": "direct", "model": "arm3"},
                                    {"controller": "autotuning_pid", "model": "tr_robot",
                                     "limit_action": "clamp"},
                                    {"controller": "self_tuning", "model": "arm3"}])
def test_warm_up_compiles_the_step_and_leaves_the_law_as_it_was(values):
    law = build_law(values)  # warm_up(law) inside
    state = {k: v.copy() for k, v in vars(law).items() if isinstance(v, np.ndarray)}
    compiled = {name: len(f.signatures) for name, f in vars(kernels).items() if hasattr(f, "signatures")}
    kernels.warm_up(law)
    for k, v in state.items():
        np.testing.assert_array_equal(vars(law)[k], v, err_msg=k)
    z = np.full(law.n, 0.1)
    law.compute(z, z, z, z, z, z if law.has_estimator else None)
    assert compiled == {name: len(f.signatures) for name, f in vars(kernels).items()
                        if hasattr(f, "signatures")}, "the first step compiled a kernel"


@pytest.mark.processes
def test_a_new_process_loads_the_kernels_from_the_disk_cache():
    build_law({"controller": "composite", "model": "tr_robot"})  # compiled or loaded: cached
    script = (
        "import json\n"
        "from adaptive_control_ros.build import build_law\n"
        "from adaptive_control_ros.laws import kernels\n"
        "from adaptive_control_ros.model import kernels as model, tree_regressor as tree\n"
        "build_law({'controller': 'composite', 'model': 'tr_robot'})\n"
        "used = [kernels.slotine_li_errors_shifted, kernels.prediction_error_step, tree.tree_stack,\n"
        "        model.passive_and_law_columns]\n"
        "print(json.dumps([(sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))"
        " for f in used]))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    for hits, misses in json.loads(out.stdout.strip().splitlines()[-1]):
        assert hits >= 1 and misses == 0



@pytest.mark.processes
@pytest.mark.parametrize("values", [{"controller": "composite", "model": "arm3"},
                                    {"controller": "indirect", "model": "tr_robot", "estimator": "sls"},
                                    {"controller": "direct", "model": "arm3", "gamma": [10.0]},
                                    {"controller": "autotuning_pid", "model": "arm3"}])
def test_a_control_step_allocates_nothing_in_its_kernels(values):
    """numba's runtime counts the arrays it allocates (NUMBA_NRT_STATS, read when numba
    starts, hence a process of its own), and each array handed to a compiled call from Python
    counts once too. Over 200 closed-loop steps, the count grows by exactly the arrays the law
    hands to its kernels: the kernels allocate nothing (their work arrays are the law's own,
    preallocated). The law is built, and so its kernels compiled, before the counting
    wrappers replace the modules' dispatchers: a kernel compiled after would find a Python
    function where it calls another kernel (with no on-disk cache yet, say)."""
    script = (
        "import json, sys\n"
        "import numpy as np\n"
        "from numba.core.registry import CPUDispatcher\n"
        "from numba.core.runtime import rtsys\n"
        "from adaptive_control_ros.build import build_law\n"
        "from adaptive_control_ros.laws import kernels\n"
        "from adaptive_control_ros.model import kernels as model, tree_regressor as tree\n"
        "handed = [0]\n"
        "def counted(kernel):\n"
        "    def call(*args):\n"
        "        for a in args:\n"
        "            handed[0] += sum(isinstance(x, np.ndarray) for x in (a if isinstance(a, tuple) else (a,)))\n"
        "        return kernel(*args)\n"
        "    return call\n"
        "law = build_law(json.loads(sys.argv[1]))  # compiled (warm_up) before the wrapping\n"
        "for module in (kernels, model, tree):\n"
        "    for name, f in list(vars(module).items()):\n"
        "        if isinstance(f, CPUDispatcher):\n"
        "            setattr(module, name, counted(f))\n"
        "states = np.random.default_rng(0).uniform(-1, 1, (200, 6, law.n))\n"
        "before, handed[0] = rtsys.get_allocation_stats().alloc, 0\n"
        "for s in states:\n"
        "    law.compute(*s[:5], s[5] if law.has_estimator else None)\n"
        "print(json.dumps([rtsys.get_allocation_stats().alloc - before, handed[0]]))\n")
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    out = subprocess.run([sys.executable, "-c", script, json.dumps(values)], capture_output=True,
                         text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    allocated, handed = json.loads(out.stdout.strip().splitlines()[-1])
    assert handed >= 200, "no kernel was called"
    assert allocated == handed, f"the kernels allocated {allocated - handed} arrays in 200 steps"
