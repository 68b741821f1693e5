"""A figure of an in-process run: the TR-robot's joints and their references, the tracking
error and the parameter estimate of the composite adaptive controller (matplotlib, no display).

    python examples/plot_a_run.py OUT.png [--duration 3]
"""
from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # files only: no window
import matplotlib.pyplot as plt  # noqa: E402

from run_a_law import run  # noqa: E402


def figure(log, out) -> None:
    """Three panels over sim time: q and q_d, q - q_d, a^."""
    fig, (top, middle, bottom) = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    for k, name in enumerate(("x (m)", "phi (rad)")):
        top.plot(log.t, log.q[:, k], label=f"{name}")
        top.plot(log.t, log.q_d[:, k], "--", label=f"{name} reference")
        middle.plot(log.t, log.position_error[:, k], label=f"{name}")
    for k in range(log.parameter_estimate.shape[1]):
        bottom.plot(log.t, log.parameter_estimate[:, k], label=f"a{k + 1}^")
    top.set_ylabel("joints")
    middle.set_ylabel("q - q_d")
    bottom.set_ylabel("estimate")
    bottom.set_xlabel("sim time (s)")
    for axes in (top, middle, bottom):
        axes.legend(loc="upper right", fontsize="small")
        axes.grid(True)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", help="the figure's file (.png, .pdf, .svg)")
    parser.add_argument("--duration", type=float, default=3.0, help="sim time (s)")
    args = parser.parse_args()
    _, log = run("composite", args.duration)
    figure(log, args.out)
    print(f"{args.out}: {len(log.t)} samples")


if __name__ == "__main__":
    main()
