"""How well a joint path excites the base parameters: the stacked base regressor along it.

Sampling the path at t_0, ..., t_K (every ``step`` over its duration) and stacking the base
regressor of the inverse dynamics ``Y(q, q', q'') beta = M q'' + C q' + g + friction`` (the
Slotine-Li regressor of ``regressor.Regressor`` with q_r' = q', q_r'' = q''):

    Y_s = [Y(q(t_0), q'(t_0), q''(t_0)); ...; Y(q(t_K), q'(t_K), q''(t_K))]   (n (K+1) x p)

least squares on ``Y_s beta = tau_s`` is as well conditioned as Y_s: its condition number
sigma_max / sigma_min (Swevers et al. 1997; Gaz et al., RA-L 2019) is the measure of the
path's excitation, infinite where the path leaves a base parameter unexcited (rank < p). The
singular values depend on the units (kg, kg m, kg m^2, N m s): the figure compares paths of one
robot, not robots.

``best_seed`` is the cheap optimisation of a ``fourier`` path: the seed, among the given ones,
whose drawn path has the smallest condition number (each path already scaled to the limits).

Command line (prints the condition number, rank and the share of each limit the path uses):

    python -m adaptive_control_ros.model.excitation trajectory_ros/config/panda_fourier.yaml
    python -m adaptive_control_ros.model.excitation trajectory_ros/config/ur5_fourier.yaml --seeds 20
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from typing import Iterable, Optional

import numpy as np

from .regressor import Regressor
from .robot_model import RobotModel


@dataclass(frozen=True)
class Excitation:
    """The stacked base regressor's condition number along a path and what it was taken on."""

    condition_number: float
    rank: int
    parameters: int
    samples: int
    singular_values: np.ndarray


def sample_times(trajectory, step: float, horizon: Optional[float] = None) -> np.ndarray:
    """t_k = k step on [0, horizon] (default: the trajectory's duration, which must be finite)."""
    horizon = trajectory.duration if horizon is None else float(horizon)
    if not (math.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon must be finite and > 0 (an endless path needs one), got "
                         f"{horizon}")
    if not (math.isfinite(step) and 0 < step <= horizon):
        raise ValueError(f"step must be in (0, horizon = {horizon:g} s], got {step}")
    return np.arange(int(math.floor(horizon / step + 1e-9)) + 1) * step


def stacked_regressor(regressor: Regressor, trajectory, times: Iterable[float]) -> np.ndarray:
    """Y_s: the base regressor Y(q, q', q'') at each time, stacked (rows joint after joint)."""
    rows = []
    for t in times:
        q, dq, ddq = trajectory(t)
        rows.append(regressor.slotine_li(q, dq, dq, ddq).copy())
    return np.vstack(rows)


def excitation(robot: RobotModel, trajectory, step: float = 0.01, horizon: Optional[float] = None,
               friction: str = "model") -> Excitation:
    """The condition number of the stacked base regressor of ``robot`` along ``trajectory``."""
    if list(trajectory.joint_names) != list(robot.joint_names):
        raise ValueError(f"the path's joints {list(trajectory.joint_names)} are not the robot's "
                         f"{list(robot.joint_names)} (same names, same order)")
    regressor = Regressor(robot, friction=friction)
    Y = stacked_regressor(regressor, trajectory, sample_times(trajectory, step, horizon))
    sigma = np.linalg.svd(Y, compute_uv=False)
    rank = int(np.sum(sigma > sigma[0] * max(Y.shape) * np.finfo(float).eps))
    condition = sigma[0] / sigma[-1] if rank == len(sigma) else math.inf
    return Excitation(float(condition), rank, regressor.p, len(Y) // robot.n, sigma)


def best_seed(robot: RobotModel, make_path, seeds: Iterable[int], step: float = 0.01,
              friction: str = "model") -> tuple[int, float, dict[int, float]]:
    """(seed, its condition number, every seed's) minimising the condition number of
    ``make_path(seed)``'s stacked base regressor over ``seeds``."""
    conditions = {int(s): excitation(robot, make_path(int(s)), step,
                                     friction=friction).condition_number for s in seeds}
    if not conditions:
        raise ValueError("best_seed needs at least one seed")
    seed = min(conditions, key=conditions.get)
    return seed, conditions[seed], conditions


def main(argv=None) -> int:
    from trajectory_ros.generators import Schedule, make_trajectory

    from ..build import ros_parameters

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("params_file", help="trajectory_node parameter file (a fourier path)")
    parser.add_argument("--step", type=float, default=0.01, help="sampling step (s)")
    parser.add_argument("--friction", default="model", help="regressor friction columns")
    parser.add_argument("--seeds", type=int, default=0,
                        help="also try seeds 0..SEEDS-1 and print the best")
    args = parser.parse_args(argv)
    values = ros_parameters(args.params_file, "trajectory")
    trajectory = Schedule.from_parameters(values).trajectory
    robot = RobotModel(values.get("model", "tr_robot"))
    result = excitation(robot, trajectory, args.step, friction=args.friction)
    print(f"{robot.path.name}: condition number {result.condition_number:.4g} of the stacked base "
          f"regressor ({result.samples} samples x {robot.n} joints, rank {result.rank} of "
          f"{result.parameters})")
    for key, share in getattr(trajectory, "usage", {}).items():
        print(f"  {key} limit used: {', '.join(f'{x:.3f}' for x in share)}")
    if args.seeds:
        data = {k: v for k, v in values.items() if k in type(trajectory).PARAMETERS}
        def make_path(seed):
            return make_trajectory(values["trajectory"], values["model"], **{**data, "seed": seed})

        seed, condition, _ = best_seed(robot, make_path, range(args.seeds), args.step, args.friction)
        print(f"best of seeds 0..{args.seeds - 1}: seed {seed}, condition number {condition:.4g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
