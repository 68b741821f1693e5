#!/usr/bin/env python3
"""The seeds' claims next to what the experiments measured here.

Reads only ``RESULTS/<experiment>/summary.json`` (written by ``analyze``) and, for quantities the
summary does not hold (a time-varying true parameter, the total variation of an estimate, the
tool position error of the URDF arms, the payload mass an estimate implies), the bags next to it
and the robot models their settings name. Prints a table, and with ``--markdown FILE`` writes
the results page (docs/results.md): each claim, the figure measured, whether it holds, and the
plots; with ``--update`` only the sections of ``--experiments``, the rest of the page kept. A
claim that does not hold is reported as not holding, with its numbers; nothing here tunes a run.

usage: claims.py [--results DIR] [--experiments NAME ...] [--markdown FILE [--update]]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from adaptive_control_ros.recording.bag_reader import pair_by_stamp, read_bag
from msgs_schema import topics


@dataclass
class Claim:
    experiment: str
    seed: str
    text: str
    measure: Callable[["Results"], tuple[str, Optional[bool]]]
    """-> (what was measured, holds: True/False, or None for a figure without a verdict)"""


class Results:
    """One experiment's summary.json and bags."""

    def __init__(self, directory: Path):
        self.dir = directory
        self.summary = json.loads((directory / "summary.json").read_text())
        self.runs = self.summary["runs"]

    def window(self, run: str, index: int, quantity: str = "position_error") -> dict:
        return self.runs[run]["windows"][index][quantity]

    def late_rms(self, run: str, joint: int = 0) -> float:
        return _num(self.window(run, -1)["rms"][joint])

    def late_max(self, run: str, joint: int = 0) -> float:
        return _num(self.window(run, -1)["max"][joint])

    def estimate(self, run: str) -> dict:
        return self.runs[run].get("parameter_estimate", {})

    def estimates_series(self, run: str) -> tuple[np.ndarray, np.ndarray]:
        state = read_bag(self.dir / run / "bag").arrays(topics.CONTROLLER_STATE)
        return state.t, state.fields["parameter_estimate"]


def _num(value) -> float:
    return float("nan") if value is None else float(value)


def _fmt(x: float) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.3g}"


def _slowest(times) -> float:
    return float("inf") if any(t is None for t in times) else max(times)


# -- report seed (002): TR-robot ---------------------------------------------------------------
def _tr_converges(law: str):
    def measure(r: Results):
        times = r.estimate(law)["convergence_time"]
        t = _slowest(times)
        return (f"every a^ within 2 % from t = {_fmt(t)} s (a^1 from {_fmt(_num(times[0]))} s); "
                f"final a^ = {np.round(r.estimate(law)['final'], 4).tolist()}", t <= 2.0)
    return measure


def _tr_x_dies_out(law: str):
    def measure(r: Results):
        t = _num(r.runs[law]["position_error_convergence_time"][0])
        return (f"|x~| < {r.summary['thresholds']['position_error'][0]:g} m from t = {_fmt(t)} s; "
                f"max |x~| after the first window {_fmt(r.late_max(law))} m", t <= 1.5)
    return measure


def _tr_direct_not_converged(r: Results):
    est = r.estimate("direct")
    worst = max(abs(e) for e in est["relative_error"])
    return (f"worst final relative error of a^ {worst:.1%}; late RMS x error "
            f"{_fmt(r.late_rms('direct'))} m vs composite {_fmt(r.late_rms('composite'))} m",
            worst > est["tolerance"])


def _tr_damping_x(r: Results):
    rms = {law: r.late_rms(law) for law in ("direct", "indirect", "composite")}
    text = ", ".join(f"{law} {_fmt(v)} m" for law, v in rms.items())
    early = _num(r.window("direct", 0)["rms"][0])
    return (f"late RMS x error: {text}; direct early {_fmt(early)} m",
            rms["direct"] > early and rms["composite"] < rms["direct"] and rms["indirect"] < rms["direct"])


def _tr_damping_phi(r: Results):
    rms = {law: r.late_rms(law, 1) for law in ("direct", "indirect", "composite")}
    return ("late RMS phi error: " + ", ".join(f"{k} {_fmt(v)} rad" for k, v in rms.items())
            + " (b |phi'| / (KD Lambda) is about 0.046 rad)", None)


def _payload_tracking(r: Results):
    out = {}
    for law in ("direct", "indirect", "composite"):
        t, a = r.estimates_series(law)
        keep = t >= 2.0
        out[law] = float(np.sqrt(np.mean((a[keep, 0] - (5.0 + np.sin(0.5 * t[keep]))) ** 2)))
    const = float(np.sqrt(np.mean(np.sin(0.5 * np.linspace(2, 15, 2000)) ** 2)))
    text = ", ".join(f"{k} {v:.3g}" for k, v in out.items())
    return (f"RMS of a^1 - a1(t) for t >= 2 s: {text} kg (a constant a^1 = 5: {const:.3g} kg)",
            max(out["indirect"], out["composite"]) < out["direct"])


def _gamma_sweep(r: Results):
    tv = {}
    for g in (100, 1000, 3000):
        _, a = r.estimates_series(f"gamma_{g}")
        tv[g] = float(np.abs(np.diff(a, axis=0)).sum())
    text = ", ".join(f"Gamma = {g}: {v:.3g}" for g, v in tv.items())
    return f"total variation of a^ over the run: {text}", tv[100] < tv[1000] < tv[3000]


def _ctc_true(r: Results):
    return f"max |x~| after 1 s: {_fmt(r.late_max('true_parameters'))} m", r.late_max("true_parameters") < 1e-4


def _ctc_double(r: Results):
    m2, m1 = r.late_max("double_parameters"), r.late_max("true_parameters")
    return (f"max |x~| after 1 s: 2a {_fmt(m2)} m, a/2 {_fmt(r.late_max('half_parameters'))} m, "
            f"true a {_fmt(m1)} m: bounded, not unstable at 1 ms", not np.isfinite(m2) or m2 > 1.0)


# -- report seed (002): XY-table ---------------------------------------------------------------
WHEEL_RADIUS_MM = 10.0
"""rx = ry = 0.01 m: a wheel angle error of 1 rad is 10 mm at the end effector."""

def _xy_converge(situation: str):
    def measure(r: Results):
        parts, ok = [], True
        for law in ("direct", "indirect", "composite"):
            rel = r.estimate(f"{situation}_{law}")["relative_error"]
            worst = max(abs(e) for e in rel)
            ok &= worst < 0.02
            parts.append(f"{law} {worst:.1%}")
        return "worst final relative error of a^: " + ", ".join(parts), ok
    return measure


def _xy_ranking(situation: str):
    def measure(r: Results):
        rms = {law: float(np.hypot(*r.window(f"{situation}_{law}", -1)["rms"][:2]))
               for law in ("direct", "indirect", "composite")}
        order = " < ".join(f"{law} {rms[law] * WHEEL_RADIUS_MM:.3g} mm"
                           for law in sorted(rms, key=rms.get))
        return f"late RMS end-effector error (rx = ry = 0.01 m): {order}", rms["composite"] < rms["direct"]
    return measure


def _xy_info(r: Results):
    rms = {run: float(np.hypot(*r.window(run, -1)["rms"][:2])) * WHEEL_RADIUS_MM for run in r.runs}
    return ("late RMS end-effector error: "
            + ", ".join(f"{k} {v:.3g} mm" for k, v in sorted(rms.items(), key=lambda kv: kv[1])), None)


# -- Choi 2003 ---------------------------------------------------------------------------------
def _choi_gain_stops(r: Results):
    settled = r.runs["tuning"]["gain"]["settled_time"]
    final = r.runs["tuning"]["gain"]["final"]
    t = _slowest(settled)
    return (f"K^ stops rising at t = {_fmt(t)} s (final K^ = {np.round(final, 1).tolist()})",
            t <= 1.5 if np.isfinite(t) else False)


def _choi_target(r: Results):
    worst = max(_num(v) for v in r.window("tuning", -1)["max"])
    return f"max |e_i| from the second pass (t >= 3 s): {_fmt(worst)} rad", worst < 0.02


def _choi_no_tuning(r: Results):
    a = max(_num(v) for v in r.window("tuning", -1)["max"])
    b = max(_num(v) for v in r.window("no_tuning", -1)["max"])
    return f"max |e_i| for t >= 3 s: tuning {_fmt(a)} rad, no tuning {_fmt(b)} rad", b > a


# -- Nicosia-Tomei 1993 --------------------------------------------------------------------------
def _robust_order(r: Results):
    rms = [float(np.linalg.norm(r.window(f"k1_{k}", -1)["rms"])) for k in (0, 100, 1000)]
    return ("RMS joint error after 0.3 s: " + ", ".join(
        f"k1 = {k}: {v:.3g} rad" for k, v in zip((0, 100, 1000), rms)), rms[0] > rms[1] > rms[2])


def _self_tuning(r: Results):
    final = max(abs(_num(v)) for v in r.runs["adaptive"]["final_position_error"])
    t = _slowest(r.runs["adaptive"]["position_error_convergence_time"])
    frozen = max(abs(_num(v)) for v in r.runs["frozen"]["final_position_error"])
    return (f"|q - q_d| < 1e-4 rad from t = {_fmt(t)} s, final {_fmt(final)} rad; "
            f"with theta^ frozen {_fmt(frozen)} rad remains", final < 1e-4 and frozen > 1e-3)


def _retune(r: Results):
    changes = [c for c in r.runs["retune"]["parameter_changes"] if c["name"] == "kd"]
    if not changes:
        return "no kd change in the bag's /parameter_events", False
    t = changes[0]["time"]  # sim time of the last state before the change (any node clock)
    bag = read_bag(r.dir / "retune" / "bag")
    state = bag.arrays(topics.CONTROLLER_STATE)
    e = np.abs(state.fields["position_error"][:, 0])
    before = e[(state.t > t - 1.0) & (state.t <= t)].max()
    after = e[(state.t > t + 0.5) & (state.t <= t + 1.5)].max()
    return (f"kd -> {changes[0]['value']} at sim t = {t:.3f} s; max |x~| in the second before "
            f"{before:.3g} m, 0.5-1.5 s after {after:.3g} m", after < before)


# -- issue 25: a payload picked up, wrong inertials (URDF arms) --------------------------------
TRAILING_WINDOW = 0.25
"""s: the tool error's RMS over the trailing quarter second is the "RMSE" that must come back
under RECOVERED (short against the 2 s target, long against the 1 ms step)."""
RECOVERED = 1e-3
"""m: "back under 1 mm"."""
PAYLOAD_DEADLINE = 2.0
"""s after the pick-up: the composite's target for tracking and for its mass estimate."""
ANCHOR = {"repo": "ZheminHuang/ros2_neuro_adaptive_control",
          "file": "docs/assets/payload_benchmark_metrics.json (v0.3.0)",
          "adaptive_mm": 6.50, "frozen_mm": 13.78}
"""The anchor's aggregate gate: median loaded TCP position RMSE over its three payloads."""


@lru_cache(maxsize=16)
def _arm_run(directory: Path, run: str) -> dict:
    """One case's bag read once: the tool position error |p(q) - p(q_d)| at every state
    (forward kinematics of the plant's model at its tool frame), the estimates, the settings."""
    from adaptive_control_ros.model.regressor import Regressor
    from adaptive_control_ros.model.robot_model import RobotModel

    summary = json.loads((directory / "summary.json").read_text())
    params = summary["runs"][run]["initial_parameters"]
    bag = read_bag(directory / run / "bag")
    robot = RobotModel(params["/plant"]["model"])
    js, ref = bag.joint_states(), bag.arrays(topics.REFERENCE)
    i, j = pair_by_stamp(js.t, ref.t)
    columns = [js.names.index(name) for name in robot.joint_names]
    q, q_d = js.position[i][:, columns], ref.fields["position"][j]
    state = bag.arrays(topics.CONTROLLER_STATE)
    _, first = np.unique(state.t, return_index=True)  # a re-announced state once
    tool_error = np.linalg.norm(robot.tool_positions(q) - robot.tool_positions(q_d), axis=1)
    return {"t": js.t[i], "tool_error": tool_error,
            "joint_error": q - q_d, "t_estimate": state.t[first],
            "estimate": state.fields["parameter_estimate"][first], "robot": robot,
            "true_parameters": Regressor(robot).model_parameters(), "params": params}


def _rms(x) -> float:
    """RMS of every value of ``x``; NaN for none (a window the run did not reach)."""
    x = np.asarray(x)
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def _trailing_rms(t: np.ndarray, e: np.ndarray, window: float) -> np.ndarray:
    """RMS of e over (t - window, t] at each sample (t in increasing order)."""
    c = np.concatenate([[0.0], np.cumsum(e ** 2)])
    start = np.searchsorted(t, t - window, side="right")
    end = np.arange(1, len(t) + 1)
    return np.sqrt((c[end] - c[start]) / (end - start))


def _back_under(t: np.ndarray, e: np.ndarray, since: float) -> float:
    """Time after ``since`` from which the trailing RMS stays under RECOVERED to the end
    (0: it never rose above it; inf: it is above it at the end)."""
    after = t >= since
    trailing = _trailing_rms(t, e, TRAILING_WINDOW)[after]
    above = np.flatnonzero(trailing > RECOVERED)
    if len(above) == 0:
        return 0.0
    if above[-1] == len(trailing) - 1:
        return float("inf")
    return float(t[after][above[-1] + 1] - since)


def _payload(r: Results, run: str):
    """(pick-up time, true mass, d_beta, beta_0) from the plant's settings in the bag."""
    from adaptive_control_ros.model.payload_map import payload_base_change
    from plant_sim_ros.payload import inertia_matrix

    a = _arm_run(r.dir, run)
    plant = a["params"]["/plant"]
    mass = float(plant["payload_mass"])
    d_beta = payload_base_change(a["robot"], mass, plant["payload_com"],
                                 inertia_matrix(plant["payload_inertia"]), plant.get("payload_frame", ""))
    return float(plant["payload_attach_time"]), mass, d_beta, a["true_parameters"]


def _payload_figures(r: Results, run: str) -> dict:
    from adaptive_control_ros.model.payload_map import implied_mass, orthogonal_fraction

    a = _arm_run(r.dir, run)
    t_pick, mass, d_beta, beta0 = _payload(r, run)
    t, e = a["t"], a["tool_error"]
    m_hat = implied_mass(a["estimate"], beta0, d_beta, mass)
    at = int(np.searchsorted(a["t_estimate"], t_pick + PAYLOAD_DEADLINE - 1e-9))
    return {"before": _rms(e[t < t_pick]), "after": _rms(e[t >= t_pick]),
            "back_under": _back_under(t, e, t_pick), "t_pick": t_pick, "mass": mass,
            "m_deadline": float(m_hat[min(at, len(m_hat) - 1)]), "m_final": float(m_hat[-1]),
            "t_final": float(a["t_estimate"][-1]),
            "across": orthogonal_fraction(a["estimate"][-1], beta0, d_beta)}


PAYLOAD_LAWS = ("computed_torque", "direct", "indirect", "composite")


def _under_text(f: dict) -> str:
    if not np.isfinite(f["back_under"]):
        return f"trailing {TRAILING_WINDOW:g} s RMSE not back under 1 mm by the end of the run"
    if f["back_under"] == 0.0:
        return f"trailing {TRAILING_WINDOW:g} s RMSE never above 1 mm after it"
    return f"trailing {TRAILING_WINDOW:g} s RMSE under 1 mm from {f['back_under']:.3g} s after it"


def _payload_law(law: str):
    def measure(r: Results):
        f = _payload_figures(r, law)
        text = (f"tool position RMSE {f['before'] * 1e3:.3g} mm before the pick-up (t < "
                f"{f['t_pick']:g} s), {f['after'] * 1e3:.3g} mm after; {_under_text(f)}")
        if law != "computed_torque":
            text += (f"; implied payload mass {f['m_deadline']:.3g} kg {PAYLOAD_DEADLINE:g} s after "
                     f"the pick-up, {f['m_final']:.3g} kg at t = {f['t_final']:.3g} s (true "
                     f"{f['mass']:g} kg; {f['across']:.0%} of the estimate's change lies across "
                     "the payload's direction)")
        return text, None
    return measure


def _composite_back_under(r: Results):
    f = _payload_figures(r, "composite")
    return _under_text(f).replace("after it", "after the pick-up"), f["back_under"] <= PAYLOAD_DEADLINE


def _composite_vs_frozen(r: Results):
    c, ct = _payload_figures(r, "composite"), _payload_figures(r, "computed_torque")
    ratio = ct["after"] / c["after"]
    return (f"tool RMSE after the pick-up: composite {c['after'] * 1e3:.3g} mm, frozen computed "
            f"torque {ct['after'] * 1e3:.3g} mm: {ratio:.3g}x", ratio >= 5.0)


def _composite_mass(r: Results):
    f = _payload_figures(r, "composite")
    error = (f["m_deadline"] - f["mass"]) / f["mass"]
    return (f"implied mass {f['m_deadline']:.3g} kg at {PAYLOAD_DEADLINE:g} s after the pick-up "
            f"({error:+.1%} of {f['mass']:g} kg); {f['m_final']:.3g} kg at t = {f['t_final']:.3g} s",
            abs(error) <= 0.05)


def _payload_anchor(r: Results):
    c, ct = _payload_figures(r, "composite"), _payload_figures(r, "computed_torque")
    return (f"anchor: {ANCHOR['adaptive_mm']:.3g} mm adaptive vs {ANCHOR['frozen_mm']:.3g} mm "
            f"frozen ({ANCHOR['frozen_mm'] / ANCHOR['adaptive_mm']:.2g}x); here: "
            f"{c['after'] * 1e3:.3g} mm composite vs {ct['after'] * 1e3:.3g} mm frozen computed "
            f"torque ({ct['after'] / c['after']:.2g}x); set-ups compared below the table", None)


def _payload_notes(r: Results) -> list[str]:
    rows = {law: _payload_figures(r, law) for law in PAYLOAD_LAWS}
    f = rows["composite"]
    lines = ["", "Beside the anchor ([ZheminHuang/ros2_neuro_adaptive_control]"
             "(https://github.com/ZheminHuang/ros2_neuro_adaptive_control), "
             f"{ANCHOR['file']}):", "",
             "| | anchor: neuro-adaptive | anchor: frozen at pick-up | here: " +
             " | here: ".join(PAYLOAD_LAWS) + " |", "|---" * (3 + len(PAYLOAD_LAWS)) + "|",
             f"| tool position RMSE after the pick-up [mm] | {ANCHOR['adaptive_mm']:.2f} | "
             f"{ANCHOR['frozen_mm']:.2f} | " + " | ".join(f"{rows[k]['after'] * 1e3:.3g}" for k in PAYLOAD_LAWS) + " |",
             "| before the pick-up [mm] | 16.6 (its unloaded phase, heavy case) | 16.6 | "
             + " | ".join(f"{rows[k]['before'] * 1e3:.3g}" for k in PAYLOAD_LAWS) + " |", "",
             "Where the two set-ups differ: the anchor simulates a UR5e with an articulated "
             "Robotiq 2F-85 gripper that grasps a free object (0.24, 0.31 and 0.36 kg, the "
             "numbers above the median over the three) through contact, at 500 Hz control on "
             "a 0.5 ms MuJoCo step; its adaptive controller is a two-layer neural network in an "
             "impedance loop, and 'frozen' holds that network's weights at the pick-up. Here "
             f"the UR5 of example-robot-data carries a {f['mass']:g} kg payload (5-8 times "
             "heavier) welded to tool0 at t = "
             f"{f['t_pick']:g} s without contact, 1 kHz lockstep control on a 1 ms step, along "
             "the Fourier excitation path; the adaptive laws estimate the 36 base parameters "
             "of the URDF's rigid-body model, and 'frozen' is computed torque with the URDF's "
             "parameters. Both errors are the tool centre point's position error in the "
             "loaded phase (here: from the pick-up to the end of the run).", "",
             "The payload's mass from an estimate: a payload welded to the tool changes only "
             "the standard parameters of wrist_3 (`Model.appendBodyToJoint` at tool0), hence "
             "the base parameters by d_beta = B d_pi, 18 of the 36 "
             "(`adaptive_control_ros.model.payload_map`); for a payload of this shape d_beta "
             "is proportional to its mass, and the mass an estimate implies is its change "
             "from the URDF's base parameters read along d_beta, "
             "m^ = m (a^ - beta_0) . d_beta / norm(d_beta)^2. The table's last figure per law says "
             "how much of the estimate's change lies across that direction (left out of m^).", ""]
    return lines


def _panda_figures(r: Results, run: str, since: float = 2.0) -> dict:
    a = _arm_run(r.dir, run)
    t, truth = a["t"], a["true_parameters"]
    keep = t >= since
    est = a["estimate"]
    scale = np.linalg.norm(truth)
    return {"joint": _rms(a["joint_error"][keep]), "tool": _rms(a["tool_error"][keep]),
            "start": float(np.linalg.norm(est[0] - truth) / scale),
            "end": float(np.linalg.norm(est[-1] - truth) / scale), "t_end": float(a["t_estimate"][-1]),
            "since": since}


def _panda_law(law: str):
    def measure(r: Results):
        f = _panda_figures(r, law)
        return (f"RMS joint error {f['joint']:.3g} rad, tool position RMSE {f['tool'] * 1e3:.3g} mm "
                f"(t >= {f['since']:g} s); norm(a^ - beta) / norm(beta) {f['start']:.2%} at the start, "
                f"{f['end']:.2%} at t = {f['t_end']:.3g} s", None)
    return measure


def _panda_tracking(r: Results):
    f = {law: _panda_figures(r, law) for law in PAYLOAD_LAWS}
    text = ", ".join(f"{law} {f[law]['tool'] * 1e3:.3g} mm" for law in PAYLOAD_LAWS)
    worst = max(f[law]["tool"] for law in PAYLOAD_LAWS[1:])
    return f"tool position RMSE for t >= 2 s: {text}", worst < f["computed_torque"]["tool"]


def _panda_notes(r: Results) -> list[str]:
    factors = (r.dir / "factors.txt").read_text().split()
    listed = ", ".join(f"{name} {float(f):.3f}" for name, f in zip(factors[::2], factors[1::2]))
    return ["", "The wrong model is a file: `adaptive_control_ros.model.perturb` writes the "
            "Panda's URDF with every link's mass and inertia multiplied by a factor drawn "
            f"uniformly from [0.5, 1.5] (seed 0: {listed}), centres of mass, kinematics and "
            "meshes as in the original, the fingers fixed closed as the plant locks them; the "
            "controller takes it as `model:=.../panda_wrong.urdf` with `a0_model_scale: 1`. "
            "Chosen over an explicit a0 because then all the controller derives from its "
            "model comes from the wrong file, as it would for a user with a wrong URDF: a^(0), "
            "and the sampled-data check of KD, which on the wrong model refuses the shipped "
            "Panda KD (T max eig(M^-1 KD) = 2.32 > 1.8); every law here runs with 0.75 x it. "
            "The distance to the true base parameters is norm(a^ - beta) / norm(beta) over the 50 "
            "(mixed units: a summary, not a per-parameter error).", ""]


NOTES = {"ur5_payload": _payload_notes, "panda_wrong_inertials": _panda_notes}
"""experiment -> the lines the results page shows after its table (from its results)."""


CLAIMS = [
    Claim("report_tr_equivalent", "002 report", "composite: every estimate (a^1 -> 5 kg) converges within about 2 s", _tr_converges("composite")),
    Claim("report_tr_equivalent", "002 report", "indirect: every estimate converges within about 2 s", _tr_converges("indirect")),
    Claim("report_tr_equivalent", "002 report", "composite: the x error dies out within about 1.5 s", _tr_x_dies_out("composite")),
    Claim("report_tr_equivalent", "002 report", "indirect: the x error dies out within about 1.5 s", _tr_x_dies_out("indirect")),
    Claim("report_tr_equivalent", "002 report", "direct (Gamma = 1000): the estimates do not converge within 6 s", _tr_direct_not_converged),
    Claim("report_tr_damping", "002 report", "with unmodelled damping b = 100: direct diverges in x, indirect and composite converge in x", _tr_damping_x),
    Claim("report_tr_damping", "002 report", "with damping the phi error grows for all three", _tr_damping_phi),
    Claim("report_tr_time_varying", "002 report", "with m2(t) = 2 + sin(0.5 t): indirect and composite track a1(t), direct cannot", _payload_tracking),
    Claim("report_tr_gamma_sweep", "002 report", "direct: the larger Gamma (100, 1000, 3000), the more the estimates oscillate", _gamma_sweep),
    Claim("ctc_baseline", "002 report", "computed torque with the true parameters tracks (|x~| < 1e-4 m)", _ctc_true),
    Claim("ctc_baseline", "002 report", "computed torque with twice the parameters is unstable", _ctc_double),
    Claim("report_xy_table", "002 report", "XY-table, situation 1: all three converge from a^(0) = 0 (estimates within 2 %)", _xy_converge("situation1")),
    Claim("report_xy_table", "002 report", "XY-table, situation 2: all three converge from a^(0) = 0 (estimates within 2 %)", _xy_converge("situation2")),
    Claim("report_xy_table", "002 report", "XY-table, situation 1: composite tracks better than direct", _xy_ranking("situation1")),
    Claim("report_xy_table", "002 report", "XY-table, situation 2: composite tracks better than direct", _xy_ranking("situation2")),
    Claim("report_xy_flexible", "002 report", "flexible XY-table (spring unmodelled): tracking of the three controllers", _xy_info),
    Claim("report_xy_observer", "002 report", "XY-table with encoder noise and the observer in the loop at 5 ms: tracking of the three controllers", _xy_info),
    Claim("choi_autotuning", "000 Choi", "K^ rises during the first second and then stops", _choi_gain_stops),
    Claim("choi_autotuning", "000 Choi", "the errors shrink to the target |e_i| < 0.02 rad", _choi_target),
    Claim("choi_autotuning", "000 Choi", "without tuning the error is larger", _choi_no_tuning),
    Claim("nicosia_robust", "001 Nicosia-Tomei", "Theorem 1: the error after the slow start shrinks as k1 grows (0, 100, 1000)", _robust_order),
    Claim("nicosia_self_tuning", "001 Nicosia-Tomei", "Theorem 2: the position error goes to zero (gravity rejected); a frozen theta^ leaves an error", _self_tuning),
    Claim("retune_live", "project", "a KD changed while the robot moves (scripts/param.sh) is in the bag and lowers the error after it", _retune),
    *[Claim("ur5_payload", "issue 25", f"{law}: tool position RMSE before and after a 2 kg pick-up at t = 5 s, time back under 1 mm, the payload mass it implies", _payload_law(law)) for law in PAYLOAD_LAWS],
    Claim("ur5_payload", "issue 25", "composite: back under 1 mm RMSE within 2 s of the pick-up", _composite_back_under),
    Claim("ur5_payload", "issue 25", "composite: at least 5x better than frozen computed torque after the pick-up", _composite_vs_frozen),
    Claim("ur5_payload", "issue 25", "composite: its mass estimate within 5 % of the payload's 2 s after the pick-up", _composite_mass),
    Claim("ur5_payload", "anchor", "ZheminHuang/ros2_neuro_adaptive_control (MuJoCo UR5e, 500 Hz): position RMSE 6.50 mm adaptive vs 13.78 mm frozen at the pick-up", _payload_anchor),
    *[Claim("panda_wrong_inertials", "issue 25", f"{law} from a model with every link's mass and inertia off by a factor in [0.5, 1.5]: tracking, and the distance of the estimate to the true base parameters", _panda_law(law)) for law in PAYLOAD_LAWS],
    Claim("panda_wrong_inertials", "issue 25", "the adaptive laws track better than computed torque with the wrong model", _panda_tracking),
]


def evaluate(results_dir: Path, experiments: Optional[list[str]]) -> list[tuple[Claim, str, Optional[bool]]]:
    rows, cache = [], {}
    for claim in CLAIMS:
        if experiments and claim.experiment not in experiments:
            continue
        directory = results_dir / claim.experiment
        if not (directory / "summary.json").is_file():
            rows.append((claim, f"not run (no {directory / 'summary.json'})", None))
            continue
        r = cache.setdefault(claim.experiment, Results(directory))
        try:
            measured, holds = claim.measure(r)
        except (KeyError, IndexError, ValueError) as err:
            measured, holds = f"cannot be measured from this run: {err!r}", False
        rows.append((claim, measured, holds))
    return rows


def verdict(holds: Optional[bool]) -> str:
    return {True: "holds", False: "does not hold", None: "measured"}[holds]


def markdown(rows, results_dir: Path, page: Path) -> str:
    lines = ["# Results: the seeds' claims against this project's simulation", "",
             "Generated by `scripts/experiments/claims.py` from the `summary.json` and bags that "
             "`scripts/experiments/all.sh` wrote; never typed. Every setting of every run is in "
             "its parameter files (the case's `run_case.sh` lists the exact commands) and in its "
             "bag. A claim that does not hold is reported so, with its numbers.", ""]
    experiment = None
    for claim, measured, holds in rows:
        if claim.experiment != experiment:
            experiment = claim.experiment
            lines += ["", f"## {experiment}", "", "| seed | claim | measured here | verdict |",
                      "|---|---|---|---|"]
        lines.append(f"| {claim.seed} | {claim.text} | {measured} | {verdict(holds)} |")
        if claims_figures_due(rows, claim):
            # the plots are copied next to the page, so it shows them wherever it is read
            figures = page.parent / "figures" / experiment
            figures.mkdir(parents=True, exist_ok=True)
            if experiment in NOTES and (results_dir / experiment / "summary.json").is_file():
                try:
                    lines += NOTES[experiment](Results(results_dir / experiment))
                except (KeyError, IndexError, ValueError) as err:
                    lines += ["", f"(the notes cannot be computed from this run: {err!r})"]
            lines.append("")
            for f in sorted((results_dir / experiment).glob("*.png")):
                shutil.copyfile(f, figures / f.name)
                lines.append(f"![{experiment} {f.stem}]({os.path.relpath(figures / f.name, page.parent)})")
            lines.append("")
    return "\n".join(lines + beyond_the_claims(page)) + "\n"


WATCHING_GIFS = ("arm3", "tr_robot", "xy_table", "xy_table_flexible")
"""docs/figures/watching/ROBOT.gif: a short run of each robot, rendered from its bag
(scripts/render.sh; docs/watching.md says how they were made)."""


def beyond_the_claims(page: Path) -> list[str]:
    """The page's last sections: the robots as rendered runs, and the studies (their own
    page, docs/studies.md, generated from the studies' outputs)."""
    lines = ["", "## The runs, rendered", "",
             "One short run per robot, rendered from its bag by `scripts/render.sh` (the robot at "
             "the bag's joint states in sim time, the reference path green, the achieved path "
             "blue); how, in [watching.md](watching.md).", ""]
    for robot in WATCHING_GIFS:
        gif = page.parent / "figures" / "watching" / f"{robot}.gif"
        if gif.is_file():
            lines.append(f"![{robot}]({os.path.relpath(gif, page.parent)})")
    lines += ["", "## Studies: tuning and sweeps", "",
              "Gain tuning (Optuna) and robustness sweeps over many in-process runs on Dask "
              "(`scripts/study.sh`), each claim settled over a range rather than at one point: "
              "the composite law's gains on the TR-robot against the report's, direct / indirect "
              "/ composite over damping b in [0, 200] and payload mass 1-3 kg, a tuned fixed PID "
              "against Choi's auto-tuning PID on arm3. The measured results, with their budgets "
              "and the machine's load, are in [studies.md](studies.md).", ""]
    return lines


def claims_figures_due(rows, claim) -> bool:
    """True for the last claim of its experiment (figures go after the experiment's table)."""
    same = [c for c, _, _ in rows if c.experiment == claim.experiment]
    return same[-1] is claim


def _sections(text: str) -> list[str]:
    """The page cut before each '## ' heading (the first piece: the title and preamble)."""
    pieces, current = [], []
    for line in text.split("\n"):
        if line.startswith("## ") and current:
            pieces.append("\n".join(current))
            current = []
        current.append(line)
    pieces.append("\n".join(current))
    return pieces


def updated_page(old: str, new: str, experiments: list[str]) -> str:
    """``old`` with the sections of ``experiments`` taken from ``new`` (replaced where ``old``
    has them, else inserted before the first section that is no experiment's); every other
    section kept as it is."""
    fresh = {piece.split("\n", 1)[0]: piece for piece in _sections(new)}
    wanted = [f"## {e}" for e in experiments if f"## {e}" in fresh]
    pieces = _sections(old)
    headings = [piece.split("\n", 1)[0] for piece in pieces]
    for heading in wanted:
        if heading in headings:
            pieces[headings.index(heading)] = fresh[heading]
            continue
        experiment_names = {c.experiment for c in CLAIMS}
        at = next((i for i, h in enumerate(headings) if i > 0 and h[3:] not in experiment_names),
                  len(pieces))
        pieces.insert(at, fresh[heading])
        headings.insert(at, heading)
    return "\n".join(pieces)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--experiments", nargs="*")
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--update", action="store_true",
                        help="with --experiments and --markdown: rewrite only those experiments' "
                             "sections of the page, every other section kept as it is")
    args = parser.parse_args(argv)
    if args.update and not (args.experiments and args.markdown and args.markdown.is_file()):
        parser.error("--update needs --experiments and an existing --markdown page")
    rows = evaluate(args.results, args.experiments)
    width = max(len(c.text) for c, _, _ in rows)
    for claim, measured, holds in rows:
        print(f"[{verdict(holds):>13}] {claim.text:<{width}}  {measured}")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        text = markdown(rows, args.results.resolve(), args.markdown.resolve())
        if args.update:
            text = updated_page(args.markdown.read_text(), text, args.experiments)
        args.markdown.write_text(text)
        print(f"claims: wrote {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
