"""An in-process closed loop, without ROS: the composite adaptive controller on the TR-robot
following the payload circle (report section 3.4.1), built from the same parameter files the
nodes take, run for a few seconds of sim time.

    python examples/run_a_law.py [--duration 3] [--law composite]

prints the RMS tracking error per joint over the last second and the parameter estimate a^
against the TR-robot's a = (a1, a2, a3) of its MJCF (report eq. 3.1-3.4).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from ament_index_python.packages import get_package_share_directory

from adaptive_control_ros.build import build_law, build_plant, build_reference, ros_parameters


def config(package: str, name: str) -> Path:
    """A parameter file installed with ``package`` (share/<package>/config/<name>)."""
    return Path(get_package_share_directory(package)) / "config" / name


def run(law: str = "composite", duration: float = 3.0, **gains):
    """(the law, the ``LoopLog`` of its run): ``law`` (tr_<law>.yaml, with ``gains`` over it) on
    the TR-robot for ``duration`` s of sim time."""
    values = {**ros_parameters(config("adaptive_control_ros", f"tr_{law}.yaml"), "controller"),
              **gains}
    plant = build_plant(ros_parameters(config("plant_sim_ros", "tr_robot.yaml"), "plant"))
    reference = build_reference(ros_parameters(config("trajectory_ros", "tr_circle.yaml"),
                                               "trajectory"))
    from adaptive_control_ros.runner import run_closed_loop

    controller = build_law(values)
    return controller, run_closed_loop(plant, controller, reference, duration)


def rms_last_second(log) -> np.ndarray:
    """RMS of q - q_d per joint over the last second of the run."""
    last = log.t >= log.t[-1] - 1.0
    return np.sqrt(np.mean(log.position_error[last] ** 2, axis=0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--law", default="composite",
                        choices=["computed_torque", "direct", "indirect", "composite"])
    parser.add_argument("--duration", type=float, default=3.0, help="sim time (s)")
    args = parser.parse_args()
    law, log = run(args.law, args.duration)
    print(f"{args.law} on the TR-robot, {args.duration:g} s, {len(log.t)} samples")
    print("RMS error over the last second [x (m), phi (rad)]:", np.array2string(
        rms_last_second(log), precision=6))
    print("a^ at the start:", np.array2string(log.parameter_estimate[0], precision=4))
    print("a^ at the end:  ", np.array2string(log.parameter_estimate[-1], precision=4))
    print("a of the MJCF:  ", np.array2string(law.regressor.model_parameters(), precision=4))


if __name__ == "__main__":
    main()
