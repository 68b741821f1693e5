"""Controller step time (``law.compute``, the core law object, no ROS) per controller type
(every law of controller_node.LAWS) and robot (arm3, tr_robot, xy_table and the URDF arms
ur5, panda; ``--robots``), median and p99.

Each law runs in closed loop with the MuJoCo plant on the robot's package reference (arm3:
arm_lines, tr_robot: tr_circle, xy_table: xy_circle, ur5 and panda: their fourier paths) for ``--duration`` sim seconds; only the
calls of ``compute`` are timed, the first 100 left out. The law is then reset and fed the same
states ``--repeats`` - 1 more times (it computes the same steps again); the repeat with the
lowest median is reported, which keeps out most of what other work on the machine adds. Gains: the package config file of the law
and robot, else the defaults (benchlib.law_gains). ``--breakdown`` also times the parts of the
composite step (regressor, filters, gain matrix, estimate update) on recorded states of arm3,
tr_robot, ur5 and panda (those of ``--robots``).

``steady`` (issue 25): the laws with a gain matrix (indirect, composite) on the URDF arms, timed
over sim seconds 4-6 of their path, after the start-up. From P(0) = I, BGF holds 15-45
eigenvalues of P within 1e-3 of k0 for the first 2-3 s, where ||P|| takes a shifted Cholesky
certificate (one O(p^3 / 3) factorisation and Temple's bound on its inverse, else two
factorisations) on nearly every step; after it, Temple's bound
(O(p^2), ``estimation.top_eigenvalue``) takes most steps. Each row also gives the share of
steps of the window that took the exact solve.
"""
from __future__ import annotations

import argparse
import inspect
import math
import time

import numpy as np

from benchlib import ROBOT_CASES, closed_loop_case, emit, law_gains, log, stats_us

DT = 1e-3


class TimedLaw:
    """The law, with the wall time of each ``compute`` and its inputs recorded."""

    def __init__(self, law, record: bool = False):
        self.law, self.times, self.inputs, self.record = law, [], [], record

    def __getattr__(self, name):
        return getattr(self.law, name)

    def compute(self, *args):
        if self.record:
            self.inputs.append([a.copy() for a in args])
        t0 = time.perf_counter()
        u = self.law.compute(*args)
        self.times.append(time.perf_counter() - t0)
        return u


def eigen_module():
    """The module of the exact ||P|| kernel: ``estimation.top_eigenvalue`` (issue 25), or
    ``estimation.kernels`` in a source tree before it (``--source``)."""
    try:
        from adaptive_control_ros.estimation import top_eigenvalue
        return top_eigenvalue
    except ImportError:
        from adaptive_control_ros.estimation import kernels
        return kernels


def step_times(duration: float, repeats: int, robots=tuple(ROBOT_CASES)) -> list[dict]:
    from adaptive_control_ros.build import LAWS
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    rows = []
    for robot in robots:
        model = RobotModel(robot)
        for name in LAWS:
            law_type, gains, source = law_gains(name, robot)
            plant, reference = closed_loop_case(robot)
            law = TimedLaw(law_type(model, gains, DT), record=True)
            log_ = run_closed_loop(plant, law, reference, duration)
            finite = bool(np.all(np.isfinite(log_.effort)))
            best = stats_us(law.times[100:])
            for _ in range(repeats - 1):
                law.law.reset()
                law.times, law.record = [], False
                for args in law.inputs:
                    law.compute(*args)
                again = stats_us(law.times[100:])
                if again["median_us"] < best["median_us"]:
                    best = again
            rows.append({"robot": robot, "law": name, "gains": source, "joints": model.n,
                         "parameters": int(law.parameter_estimate.size), "finite": finite,
                         "repeats": repeats, **best})
            log(f"  {robot:9s} {name:16s} median {rows[-1]['median_us']:6.1f} us  "
                f"p99 {rows[-1]['p99_us']:6.1f} us")
    return rows


STEADY_WINDOW = (4.0, 6.0)
"""Sim seconds of the steady rows."""
EXACT_NORM_PART = "the exact ||P|| kernel alone (for comparison)"
"""The composite breakdown's part: ``largest_eigenvalue`` on the step's P, timed alone."""


def steady_step_times(repeats: int, robots=("ur5", "panda")) -> list[dict]:
    """The steps of indirect and composite on ``robots`` over STEADY_WINDOW (module docstring),
    the fastest of ``repeats`` replays, with the share of exact ||P|| solves in the window."""
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    first, last = (int(round(t / DT)) for t in STEADY_WINDOW)
    rows = []
    for robot in robots:
        model = RobotModel(robot)
        for name in ("indirect", "composite"):
            law_type, gains, source = law_gains(name, robot)
            plant, reference = closed_loop_case(robot)
            law = TimedLaw(law_type(model, gains, DT), record=True)
            run_closed_loop(plant, law, reference, STEADY_WINDOW[1])
            inputs, best = law.inputs[:last], None
            for _ in range(repeats):
                law.law.reset()
                law.times, law.record = [], False
                for i, args in enumerate(inputs):
                    if i == first:
                        solves = law.gain_matrix.norm_state[-1]
                    law.compute(*args)
                stats = stats_us(law.times[first:])
                if best is None or stats["median_us"] < best["median_us"]:
                    best = stats
            share = (law.gain_matrix.norm_state[-1] - solves) / (len(inputs) - first)
            rows.append({"robot": robot, "law": name, "gains": source, "window_s": list(STEADY_WINDOW),
                         "parameters": int(law.parameter_estimate.size), "exact_norm_share": share,
                         "repeats": repeats, **best})
            log(f"  {robot:9s} {name:16s} steady median {best['median_us']:6.1f} us  "
                f"p99 {best['p99_us']:6.1f} us  exact ||P|| on {100 * share:.0f} % of the steps")
    return rows


def composite_breakdown(robot: str = "arm3", duration: float = 2.0) -> dict:
    """Median time of each part of CompositeLaw.compute, each part timed alone on the states
    of a closed-loop run, in the order compute() calls them (the compiled step of issue 14;
    ``composite_breakdown_numpy`` for a source tree whose laws are numpy code)."""
    from adaptive_control_ros.laws import adaptive
    if not hasattr(adaptive, "kernels"):
        return composite_breakdown_numpy(robot, duration)
    import pinocchio as pin
    from adaptive_control_ros.laws import kernels
    estimation = eigen_module()
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    law_type, gains, _ = law_gains("composite", robot)
    plant, reference = closed_loop_case(robot)
    timed = TimedLaw(law_type(RobotModel(robot), gains, DT), record=True)
    run_closed_loop(plant, timed, reference, duration)
    law, clock = timed.law, time.perf_counter
    standard = law.regressor.standard
    # a tree of 1-DOF joints: one compiled pass (issue 25), else 2n + 3 Pinocchio calls
    tree = getattr(standard, "_tree", None) is not None
    pinocchio_calls = 0 if tree else 2 * law.n + 3
    # ||P|| as the step computes it (issue 25: tracked from the last step's state), timed again
    # alone on a copy of that state; the exact kernel alone beside it
    tracked = hasattr(law.gain_matrix, "norm_state")
    names = ["errors and s (kernel)", "regressor Y, Yp, Yg (" + (
        "one compiled pass, assembly kernel)" if tree else "Pinocchio + assembly kernel)"),
        f"of which {pinocchio_calls} Pinocchio calls", "step kernel (filter, effort, e, a^, P, ||P||)"]
    names += ["of which ||P|| (tracked, as the step runs it)"] if tracked else []
    names += [EXACT_NORM_PART]
    parts: dict[str, list] = {k: [] for k in names}
    p = law.regressor.p
    if hasattr(estimation, "eigen_work_size"):  # one work array
        eigen_work = (np.empty(estimation.eigen_work_size(p)),)
    else:  # a source tree of 2026-12-17: A, v, u
        eigen_work = (np.empty((p, p)), np.empty(p), np.empty(p))
    if tracked:
        norm_work = np.empty(estimation.norm_work_size(p))
    regressor, model, data, zero = pin.computeJointTorqueRegressor, standard._model, standard._data, standard._zero
    # the step kernel takes the regressor stack (Y, Yp, Yg) as one array; as three before
    takes_stack = "regressors" in inspect.signature(kernels.prediction_error_step.py_func).parameters
    law.reset()
    for q, dq, q_d, dq_d, ddq_d, effort in timed.inputs:
        t = [clock()]
        law._errors(q, dq, q_d, dq_d, ddq_d, law._s)
        t.append(clock())
        regressors = law.regressor.all(q, dq, law._dq_r, law._ddq_r)
        stacked = (regressors,) if takes_stack else tuple(regressors)
        t.append(clock())
        for _ in range(pinocchio_calls):  # the same number of calls on this state
            regressor(model, data, q, dq, zero)
        t.append(clock())
        gm, f = law.gain_matrix, law.filter
        if tracked:
            state, norm_before = gm.norm_state.copy(), gm.norm
        if hasattr(law, "advance"):
            law.advance(regressors, effort)
        else:  # a source tree of 2026-12-17: the kernel called by the bench
            status, norm, rate = kernels.prediction_error_step(
                *stacked, effort, law._s, law._minus_kd, law._a, law.sliding_variable,
                law.parameter_estimate, law.effort, f.lambda_f, f.mu, f.b, f.c, f.started, f.Z,
                f.X_prev, f.y, f.W, law.prediction_error, gm.P, gm.code, gm.dt, gm.forgetting,
                gm.k0, gm.norm, law._hR, law._h, law.uses_tracking_error, law._lower, law._upper,
                law._bounded)
            f.started, gm.norm, gm.rate = True, norm, rate
        t.append(clock())
        if tracked:  # inside the step already: timed again alone, from the state before it
            mu = math.exp(-gm.rate * DT)
            estimation.largest_eigenvalue_tracked(gm.P, state, mu, norm_before / mu,
                                                  gm.norm_tolerance, norm_work)
            t.append(clock())
        estimation.largest_eigenvalue(gm.P, *eigen_work)
        t.append(clock())
        for samples, a, b in zip(parts.values(), t[:-1], t[1:]):
            samples.append(b - a)
    medians = {k: float(np.median(v[100:]) * 1e6) for k, v in parts.items()}
    total = stats_us(timed.times[100:])
    row = {"robot": robot, "parameters": int(law.parameter_estimate.size), "parts_median_us": medians,
           "compute": total}
    if hasattr(law.gain_matrix, "norm_state"):  # issue 25: ||P|| tracked, exact on this share
        row["exact_norm_share"] = float(law.gain_matrix.norm_state[-1] / len(timed.inputs))
    return row


def composite_breakdown_numpy(robot: str = "arm3", duration: float = 2.0) -> dict:
    """The parts of the numpy composite step (source trees before issue 14)."""
    from scipy.linalg import blas
    from adaptive_control_ros.estimation.estimators import spectral_norm
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    law_type, gains, _ = law_gains("composite", robot)
    plant, reference = closed_loop_case(robot)
    timed = TimedLaw(law_type(RobotModel(robot), gains, DT), record=True)
    run_closed_loop(plant, timed, reference, duration)
    law, clock = timed.law, time.perf_counter
    parts: dict[str, list] = {k: [] for k in (
        "errors and s", "regressor Y, Yp, Yg (Pinocchio)", "filters W, y", "effort Y a - KD s",
        "prediction error e", "P W^T, a^ -= k1 T P Y^T s", "estimate update a^",
        "gain matrix P update", "of which ||P|| (Eigen)")}
    law.reset()
    for q, dq, q_d, dq_d, ddq_d, effort in timed.inputs:
        t = [clock()]
        law._errors(q, dq, q_d, dq_d, ddq_d)
        t.append(clock())
        Y, Yp, Yg = law.regressor.all(q, dq, law._dq_r, law._ddq_r)
        t.append(clock())
        W, y = law.filter.update(Yp, Yg, effort)
        t.append(clock())
        law._effort(Y)
        t.append(clock())
        np.matmul(W, law._a, out=law.prediction_error)
        law.prediction_error -= y
        t.append(clock())
        gm = law.gain_matrix
        np.matmul(gm.P, law._Wt, out=law._PWt)
        np.matmul(law.sliding_variable, Y, out=law._Ys)
        blas.dgemv(-law._h, gm.P.T, law._Ys, 1.0, law._a, overwrite_y=1)
        t.append(clock())
        law._prediction_update(law._a, law._PWt, law._hR, W, y)
        t.append(clock())
        gm.step(W, law._PWt)
        t.append(clock())
        spectral_norm(gm.P, gm._eigen)  # inside the update already: timed again alone
        t.append(clock())
        for (name, samples), a, b in zip(parts.items(), t[:-1], t[1:]):
            samples.append(b - a)
    medians = {k: float(np.median(v[100:]) * 1e6) for k, v in parts.items()}
    total = stats_us(timed.times[100:])
    return {"robot": robot, "parameters": int(law.parameter_estimate.size), "parts_median_us": medians,
            "compute": total}


def call_costs() -> dict:
    """Median wall time of one numpy call on 3 values, one Pinocchio regressor evaluation
    (arm3), a 3 x 16 by 16 x 16 product, the largest eigenvalue of a 16 x 16 gain matrix
    (LAPACK dsyev and the law's kernel, or Eigen's solver in older trees) and the call of a
    compiled function that does nothing, with no arguments and with 31: the units a step is
    made of."""
    import pinocchio as pin
    from adaptive_control_ros.estimation.estimators import spectral_norm
    from adaptive_control_ros.model.robot_model import RobotModel
    robot = RobotModel("arm3")
    data = robot.model.createData()
    q, v, out = np.full(3, 0.1), np.full(3, 0.2), np.zeros(3)
    P = np.random.default_rng(0).normal(size=(16, 16))
    P = P @ P.T + np.eye(16)

    def median(f, n=5000):
        t = []
        for _ in range(n):
            t0 = time.perf_counter()
            f()
            t.append(time.perf_counter() - t0)
        return float(np.median(t) * 1e6)

    from scipy.linalg import lapack
    W, WP = np.ones((3, 16)), np.zeros((3, 16))
    costs = {"numpy_add_3_us": median(lambda: np.add(q, v, out=out)),
             "matmul_3x16_16x16_us": median(lambda: np.matmul(W, P, out=WP)),
             "dsyev_16_us": median(lambda: lapack.dsyev(P, compute_v=0)),
             "pinocchio_regressor_us": median(
                 lambda: pin.computeJointTorqueRegressor(robot.model, data, q, v, v))}
    from numba import njit
    nothing = njit(lambda *args: 0)
    args31 = tuple([P] * 24 + [1.0] * 7)  # the arity of the indirect/composite step kernel
    nothing(), nothing(*args31)  # compiled for these types before timing
    costs["numba_call_0_args_us"] = median(lambda: nothing())
    costs["numba_call_31_args_us"] = median(lambda: nothing(*args31))
    try:
        estimation = eigen_module()
        work = ((np.empty(estimation.eigen_work_size(16)),) if hasattr(estimation, "eigen_work_size")
                else (np.empty((16, 16)), np.empty(16), np.empty(16)))  # 2026-12-17: A, v, u
        costs["largest_eigenvalue_kernel_16_us"] = median(
            lambda: estimation.largest_eigenvalue(P, *work))
    except ImportError:  # a source tree before the kernels: Eigen's solver
        import eigenpy
        solver = eigenpy.SelfAdjointEigenSolver(16)
        costs["eigen_16_us"] = median(lambda: spectral_norm(P, solver))
    return costs


def norm_alternatives(robot: str = "arm3", duration: float = 2.0) -> dict:
    """||P|| without an eigenvalue problem, tried on the gain matrices of a composite run:
    a warm-started power iteration (k iterations per step) and one inverse iteration with a
    shift sigma = theta (1 + 1e-8) + 2 r above the Rayleigh quotient theta of the last vector
    (r its residual; a successful Cholesky of sigma I - P proves sigma > ||P||). Reported: the
    share of steps within 1e-12 of LAPACK's value and the largest relative error."""
    from scipy.linalg import lapack
    from adaptive_control_ros.model.robot_model import RobotModel
    from adaptive_control_ros.runner import run_closed_loop
    law_type, gains, _ = law_gains("composite", robot)
    law = law_type(RobotModel(robot), gains, DT)
    matrices = []

    class Keep(TimedLaw):
        def compute(self, *args):
            u = self.law.compute(*args)
            matrices.append(self.law.gain_matrix.P.copy())
            return u

    plant, reference = closed_loop_case(robot)
    run_closed_loop(plant, Keep(law), reference, duration)
    p = matrices[0].shape[0]
    exact = np.array([lapack.dsyev(P, compute_v=0)[0][-1] for P in matrices])
    out = {"parameters": p, "steps": len(matrices)}
    for k in (1, 3):
        v, est = np.ones(p) / np.sqrt(p), []
        for P in matrices:
            for _ in range(k):
                w = P @ v
                v = w / np.sqrt(w @ w)
            est.append(v @ P @ v)
        err = (exact - np.array(est)) / exact
        out[f"power_{k}"] = {"within_1e-12": float(np.mean(np.abs(err) <= 1e-12)),
                             "max_error": float(np.abs(err).max())}
    v, est, certified = np.ones(p) / np.sqrt(p), [], 0
    for P in matrices:
        w = P @ v
        theta = v @ w
        sigma = theta * (1 + 1e-8) + 2 * np.sqrt(max(w @ w - theta * theta, 0.0))
        _, x, info = lapack.dposv(sigma * np.eye(p) - P, v)
        if info == 0:
            certified += 1
            v = x / np.sqrt(x @ x)
        est.append(v @ P @ v)
    err = (exact - np.array(est)) / exact
    out["inverse_iteration"] = {"within_1e-12": float(np.mean(np.abs(err) <= 1e-12)),
                                "max_error": float(np.abs(err).max()),
                                "median_error": float(np.median(np.abs(err))),
                                "shift_certified": certified / len(matrices)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=2.0, help="sim seconds per law")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--robots", nargs="+", choices=tuple(ROBOT_CASES), default=tuple(ROBOT_CASES))
    parser.add_argument("--breakdown", action="store_true")
    args = parser.parse_args()
    log("controller step times (law.compute, in closed loop)")
    result = {"steps": step_times(args.duration, args.repeats, args.robots)}
    arms = [robot for robot in ("ur5", "panda") if robot in args.robots]
    if arms and hasattr(eigen_module(), "largest_eigenvalue_tracked"):
        result["steady"] = steady_step_times(args.repeats, arms)
    if args.breakdown:
        result["composite_breakdown"] = [composite_breakdown(r) for r in ("arm3", "tr_robot", "ur5",
                                                                          "panda")
                                         if r in args.robots]
        result["call_costs"] = call_costs()
        result["norm_alternatives"] = norm_alternatives()
    emit(result)


if __name__ == "__main__":
    main()
