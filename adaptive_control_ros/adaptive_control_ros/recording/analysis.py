"""analyze: figures and summary.json of one or more runs, read from their bags only.

Per run: tracking errors e = q - q_d and e' = q' - q_d' of the plant's /joint_states against the
/reference of the same stamp, the applied efforts of /joint_states, the law's parameter estimate
a^ and tuned gains of /controller/state, and the /parameter_events. Several bags are overlaid in
one figure per quantity, as the seeds compare controllers.

summary.json holds per run and joint the RMS and maximum error over the stated windows, the
convergence time of each error and estimate (first sample time after which it stays below its
threshold), the final estimates and their error against the true parameters, the gains, and
every parameter declared or changed, with its sim time.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from msgs_schema import topics  # noqa: E402

from .bag_reader import Bag, pair_by_stamp, read_bag, seconds_array_ns  # noqa: E402

DEFAULT_POSITION_THRESHOLD = 1e-3
"""|q - q_d| below which a joint counts as converged (m or rad)."""
DEFAULT_ESTIMATE_TOLERANCE = 0.02
"""|a^_i - a_i| / |a_i| below which an estimate counts as converged (2 %, the digest's check)."""
GAIN_SETTLED = 1e-9
"""A tuned gain has settled (tuning stopped) once it stays within this relative distance of its
final value (Choi 2003: K^ stops rising inside the non-tuning region)."""


@dataclass
class Run:
    """The time series of one bag that the figures and the summary use."""

    label: str
    bag: Bag
    joints: list[str]
    t: np.ndarray  # stamps present in both /joint_states and /reference
    position_error: np.ndarray
    velocity_error: np.ndarray
    t_state: np.ndarray  # every /joint_states stamp, once
    effort: np.ndarray
    t_controller: np.ndarray
    estimate: np.ndarray  # rows = /controller/state stamps; 0 columns without estimates
    gain: np.ndarray


def load_run(path: Path | str, label: str, joints: Optional[Sequence[str]] = None) -> Run:
    """Read one bag: the reference's joints are ``joints`` or, by default, all joint-state names."""
    bag = read_bag(path)
    js = bag.joint_states(topics.JOINT_STATES)
    ref = bag.arrays(topics.REFERENCE)
    width = ref.fields["position"].shape[1]
    joints = list(joints) if joints else list(js.names)
    missing = [j for j in joints if j not in js.names]
    if missing:
        raise ValueError(f"{path}: joints {missing} not in /joint_states {list(js.names)}")
    if len(joints) != width:
        raise ValueError(
            f"{path}: /reference has {width} joints, /joint_states {list(js.names)}: "
            "name the reference's joints with --joints"
        )
    col = [js.names.index(j) for j in joints]
    i, j = pair_by_stamp(js.t, ref.t)
    first = np.unique(seconds_array_ns(js.t), return_index=True)[1]  # a repeated state counts once
    ctrl = bag.arrays(topics.CONTROLLER_STATE) if topics.CONTROLLER_STATE in bag.types else None
    no_columns = np.zeros((0, 0))
    controller = ctrl.fields if ctrl is not None else {}
    return Run(
        label=label, bag=bag, joints=joints, t=js.t[i],
        position_error=js.position[i][:, col] - ref.fields["position"][j],
        velocity_error=js.velocity[i][:, col] - ref.fields["velocity"][j],
        t_state=js.t[first], effort=js.effort[first][:, col],
        t_controller=ctrl.t if ctrl is not None else np.zeros(0),
        estimate=controller.get("parameter_estimate", no_columns),
        gain=controller.get("gain", no_columns),
    )


def convergence_time(t: np.ndarray, error: np.ndarray, threshold) -> list[Optional[float]]:
    """Per column, the first ``t`` from which |error| < threshold holds to the end; None if the
    last sample is not below it."""
    above = np.abs(error) >= np.asarray(threshold, dtype=float)
    out = []
    for column in above.T:
        if column.size == 0 or column[-1]:
            out.append(None)
        else:
            last_above = np.flatnonzero(column)
            out.append(float(t[last_above[-1] + 1] if last_above.size else t[0]))
    return out


def window_metrics(t: np.ndarray, error: np.ndarray, start: float, end: float) -> dict:
    """Samples with start <= t < end: their count, RMS and max |error| per column."""
    e = error[(t >= start) & (t < end)]
    if e.shape[0] == 0:
        return {"samples": 0, "rms": None, "max": None}
    return {
        "samples": int(e.shape[0]),
        "rms": np.sqrt(np.mean(e**2, axis=0)).tolist(),
        "max": np.max(np.abs(e), axis=0).tolist(),
    }


def _clean(value):
    """JSON-safe: numpy to Python, NaN and Inf to None."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_clean(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def summarize(
    run: Run,
    windows: Sequence[tuple[float, float]],
    position_threshold,
    true_parameters: Optional[Sequence[float]] = None,
    estimate_tolerance: float = DEFAULT_ESTIMATE_TOLERANCE,
) -> dict:
    """The summary.json entry of one run (see docs/recording_analysis.md for the keys)."""
    out = {
        "bag": str(run.bag.path),
        "joints": run.joints,
        "message_counts": run.bag.counts,
        "samples": int(run.t.size),
        "start": float(run.t[0]) if run.t.size else None,
        "end": float(run.t[-1]) if run.t.size else None,
        "windows": [
            {
                "start": start, "end": end,
                "position_error": window_metrics(run.t, run.position_error, start, end),
                "velocity_error": window_metrics(run.t, run.velocity_error, start, end),
            }
            for start, end in windows
        ],
        "position_error_convergence_time": convergence_time(
            run.t, run.position_error, position_threshold
        ),
        "final_position_error": run.position_error[-1].tolist() if run.t.size else None,
    }
    if run.estimate.shape[1]:
        estimate = {"initial": run.estimate[0].tolist(), "final": run.estimate[-1].tolist()}
        if true_parameters is not None:
            a = np.asarray(true_parameters, dtype=float)
            if a.size != run.estimate.shape[1]:
                raise ValueError(
                    f"{run.label}: {a.size} true parameters for {run.estimate.shape[1]} estimates"
                )
            error = run.estimate[-1] - a
            estimate.update(
                true=a.tolist(), error=error.tolist(), relative_error=(error / np.abs(a)).tolist(),
                tolerance=estimate_tolerance,
                convergence_time=convergence_time(
                    run.t_controller, run.estimate - a, estimate_tolerance * np.abs(a)
                ),
            )
        out["parameter_estimate"] = estimate
    if run.gain.shape[1]:
        final = run.gain[-1]
        out["gain"] = {
            "initial": run.gain[0].tolist(), "final": final.tolist(),
            "settled_time": convergence_time(
                run.t_controller, run.gain - final, GAIN_SETTLED * np.maximum(1.0, np.abs(final))
            ),
        }
    events = run.bag.parameter_events()
    out["parameter_changes"] = [
        {"time": e.time, "stamp": e.stamp, "node": e.node, "name": e.name, "value": e.value,
         "kind": e.kind}
        for e in events if e.kind != "new"
    ]
    initial: dict[str, dict] = {}
    for e in events:
        if e.kind == "new":
            initial.setdefault(e.node, {})[e.name] = e.value
    out["initial_parameters"] = initial
    return out


LINE_STYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "x")
MARKS_PER_LINE = 12


def run_styles(count: int, samples: int) -> list[dict]:
    """Plot keywords of ``count`` overlaid runs of ``samples`` points each, so that every run
    stays visible where the lines coincide (the demo's indirect and composite errors): the
    first run widest and solid, each next one thinner and in another dash pattern on top, and
    each with its own marker, the runs' markers staggered along the line."""
    step = max(1, samples // MARKS_PER_LINE)
    return [{"linestyle": LINE_STYLES[i % len(LINE_STYLES)], "linewidth": max(0.9, 2.8 - 1.4 * i),
             "marker": MARKERS[i % len(MARKERS)], "markersize": 4.0, "markerfacecolor": "none",
             "markevery": (i * step // max(count, 1), step), "zorder": 2 + i}
            for i in range(count)]


def _figure(runs: list[Run], series, rows: Sequence[str], title: str, path: Path,
            truth: Optional[Sequence[float]] = None) -> None:
    """One subplot per row, every run overlaid (``run_styles``); ``series(run)`` gives
    (t, values)."""
    fig, axes = plt.subplots(len(rows), 1, sharex=True, squeeze=False,
                             figsize=(8, 1.0 + 2.2 * len(rows)))
    data = [series(run) for run in runs]
    styles = run_styles(len(runs), max((t.size for t, _ in data), default=1))
    for run, (t, values), style in zip(runs, data, styles):
        for k, ax in enumerate(axes[:, 0]):
            if k < values.shape[1]:
                ax.plot(t, values[:, k], label=run.label, **style)
    for k, (ax, name) in enumerate(zip(axes[:, 0], rows)):
        if truth is not None:
            ax.axhline(truth[k], color="k", linestyle="--", linewidth=0.8, label="true")
        ax.set_ylabel(name)
        ax.grid(True, linewidth=0.3)
    axes[0, 0].set_title(title)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("sim time t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_figures(runs: list[Run], out: Path, true_parameters=None) -> list[str]:
    """PNG per quantity; estimates and gains only where a run has them."""
    joints = max((r.joints for r in runs), key=len)
    figures = [
        ("position_error.png", lambda r: (r.t, r.position_error), [f"{j}: q - q_d" for j in joints],
         "position error", None),
        ("velocity_error.png", lambda r: (r.t, r.velocity_error), [f"{j}: q' - q_d'" for j in joints],
         "velocity error", None),
        ("effort.png", lambda r: (r.t_state, r.effort), [f"{j}: effort" for j in joints],
         "applied effort", None),
    ]
    n_est = max(r.estimate.shape[1] for r in runs)
    if n_est:
        figures.append(("parameter_estimates.png", lambda r: (r.t_controller, r.estimate),
                        [f"a^{k + 1}" for k in range(n_est)], "parameter estimates",
                        true_parameters))
    n_gain = max(r.gain.shape[1] for r in runs)
    if n_gain:
        figures.append(("gains.png", lambda r: (r.t_controller, r.gain),
                        [f"gain {k + 1}" for k in range(n_gain)], "tuned gains", None))
    for name, series, rows, title, truth in figures:
        _figure(runs, series, rows, title, out / name, truth)
    return [name for name, *_ in figures]


def _window(text: str) -> tuple[float, float]:
    start, sep, end = text.partition(":")
    if not sep:
        raise argparse.ArgumentTypeError(f"window {text!r} is not START:END")
    try:
        return float(start or 0.0), float(end) if end else math.inf
    except ValueError:
        raise argparse.ArgumentTypeError(f"window {text!r}: START and END are seconds") from None


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="analyze", description=__doc__.splitlines()[0])
    p.add_argument("bags", nargs="+", type=Path, help="rosbag2 directories, one per run")
    p.add_argument("--out", required=True, type=Path, help="directory for the PNGs and summary.json")
    p.add_argument("--labels", nargs="+", help="one label per bag (default: the bag directory names)")
    p.add_argument("--true-parameters", nargs="+", type=float, help="true a, against the estimates")
    p.add_argument("--windows", nargs="+", type=_window, default=[(0.0, math.inf)],
                   help="START:END sim-time windows (s) of the RMS and max errors, END optional "
                        "(default 0: the whole run); start <= t < end")
    p.add_argument("--joints", nargs="+", help="the reference's joints (default: all joint states)")
    p.add_argument("--position-threshold", nargs="+", type=float,
                   default=[DEFAULT_POSITION_THRESHOLD],
                   help="convergence threshold of |q - q_d|: one value or one per joint")
    p.add_argument("--estimate-tolerance", type=float, default=DEFAULT_ESTIMATE_TOLERANCE,
                   help="relative convergence tolerance of the estimates")
    args = p.parse_intermixed_args(argv)
    if args.labels and len(args.labels) != len(args.bags):
        p.error(f"{len(args.labels)} labels for {len(args.bags)} bags")
    return args


def default_labels(bags: Sequence[Path]) -> list[str]:
    """The bag directory names, with their parent's where two names are the same."""
    names = [b.resolve().name for b in bags]
    if len(set(names)) == len(names):
        return names
    return [f"{b.resolve().parent.name}/{b.resolve().name}" for b in bags]


def analyze(args: argparse.Namespace) -> dict:
    labels = args.labels or default_labels(args.bags)
    runs = [load_run(b, label, args.joints) for b, label in zip(args.bags, labels)]
    threshold = args.position_threshold
    if len(threshold) not in (1, len(runs[0].joints)):
        raise ValueError(f"{len(threshold)} position thresholds for joints {runs[0].joints}")
    args.out.mkdir(parents=True, exist_ok=True)
    summary = {
        "thresholds": {
            "position_error": threshold,
            "estimate_relative_tolerance": args.estimate_tolerance,
        },
        "windows": [list(w) for w in args.windows],
        "runs": {
            r.label: summarize(r, args.windows, threshold, args.true_parameters,
                               args.estimate_tolerance)
            for r in runs
        },
        "figures": write_figures(runs, args.out, args.true_parameters),
    }
    summary = _clean(summary)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    try:
        analyze(args)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        print(f"analyze: {exc}", file=sys.stderr)
        return 1
    print(f"analyze: wrote {args.out / 'summary.json'} and figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
