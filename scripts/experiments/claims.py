#!/usr/bin/env python3
"""The seeds' claims next to what the experiments measured here.

Reads only ``RESULTS/<experiment>/summary.json`` (written by ``analyze``) and, for quantities the
summary does not hold (a time-varying true parameter, the total variation of an estimate), the
bags next to it. Prints a table, and with ``--markdown FILE`` writes the results page
(docs/results.md): each claim, the figure measured, whether it holds, and the plots. A claim
that does not hold is reported as not holding, with its numbers; nothing here tunes a run.

usage: claims.py [--results DIR] [--experiments NAME ...] [--markdown FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from adaptive_control_ros.recording.bag_reader import read_bag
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--experiments", nargs="*")
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args(argv)
    rows = evaluate(args.results, args.experiments)
    width = max(len(c.text) for c, _, _ in rows)
    for claim, measured, holds in rows:
        print(f"[{verdict(holds):>13}] {claim.text:<{width}}  {measured}")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(markdown(rows, args.results.resolve(), args.markdown.resolve()))
        print(f"claims: wrote {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
