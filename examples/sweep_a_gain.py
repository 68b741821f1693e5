"""A sweep of one gain, in process: the feedback gain KD of the composite adaptive controller
on the TR-robot (report eq. 2.3), each value one closed-loop run of the same path.

    python examples/sweep_a_gain.py [--kd 25 50 100 200] [--duration 2]

prints, per KD, the RMS tracking error per joint over the last second and the largest |effort|.
For many gains, random plant conditions or Optuna, see scripts/study.sh (docs/studies.md).
"""
from __future__ import annotations

import argparse

import numpy as np

from run_a_law import rms_last_second, run


def sweep(kd_values, duration: float = 2.0) -> dict[float, dict]:
    """KD -> {"rms": RMS error per joint over the last second, "max_effort": per joint}."""
    results = {}
    for kd in kd_values:
        _, log = run("composite", duration, kd=[float(kd)] * 2)
        results[float(kd)] = {"rms": rms_last_second(log),
                              "max_effort": np.abs(log.effort).max(axis=0)}
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kd", type=float, nargs="+", default=[25.0, 50.0, 100.0, 200.0])
    parser.add_argument("--duration", type=float, default=2.0, help="sim time per run (s)")
    args = parser.parse_args()
    print("KD     RMS error x (m)  RMS error phi (rad)  max |effort| x (N)  phi (N m)")
    for kd, r in sweep(args.kd, args.duration).items():
        print(f"{kd:<6g} {r['rms'][0]:<16.3e} {r['rms'][1]:<20.3e} "
              f"{r['max_effort'][0]:<19.2f} {r['max_effort'][1]:.2f}")


if __name__ == "__main__":
    main()
