"""The stacked base regressor along a path and its condition number (model/excitation.py):
the stack is the inverse dynamics MuJoCo computes along the path (an oracle independent of
Pinocchio), a path that leaves parameters unexcited gets an infinite condition number, the seed
search returns the best seed, and each shipped Fourier path excites every base parameter."""
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from adaptive_control_ros.build import ros_parameters
from adaptive_control_ros.model import excitation as ex
from adaptive_control_ros.model.regressor import Regressor
from adaptive_control_ros.model.robot_model import RobotModel
from trajectory_ros.generators import Schedule, make_trajectory

CONFIG = Path(__file__).resolve().parents[2] / "trajectory_ros" / "config"


@pytest.mark.parametrize("model", ["arm3", "ur5", "panda"])
def test_the_stack_is_mujocos_inverse_dynamics_along_the_path(model):
    """Y_s a = [tau(t_0); tau(t_1); ...] with a the description's base parameters and tau
    MuJoCo's mj_inverse (M q'' + bias + damping q', armature included) at each sample."""
    robot = RobotModel(model)
    g = make_trajectory("fourier", model)
    times = ex.sample_times(g, 0.25)
    regressor = Regressor(robot)
    Y = ex.stacked_regressor(regressor, g, times)
    data = mujoco.MjData(robot.mj_model)
    torques = []
    for t in times:
        data.qpos[:], data.qvel[:], data.qacc[:] = g(t)
        mujoco.mj_inverse(robot.mj_model, data)
        torques.append(data.qfrc_inverse.copy())
    torques = np.concatenate(torques)
    assert Y.shape == (len(times) * robot.n, regressor.p)
    np.testing.assert_allclose(Y @ regressor.model_parameters(), torques, rtol=0,
                               atol=1e-9 * np.abs(torques).max())


def test_condition_number_finite_along_the_path_infinite_off_it():
    robot = RobotModel("arm3")
    result = ex.excitation(robot, make_trajectory("fourier", "arm3"))
    sigma = result.singular_values
    assert result.rank == result.parameters == len(sigma) == 16
    assert result.samples == 1334  # t = 0, 0.01, ..., 13.33 s
    assert result.condition_number == sigma[0] / sigma[-1]
    assert math.isfinite(result.condition_number)
    # a point-to-point motion in a plane (q1 still) cannot tell the base yaw's inertia apart
    planar = ex.excitation(robot, make_trajectory("min_jerk", "arm3", goal=[0.0, 0.5, 1.0]))
    assert planar.rank < planar.parameters and planar.condition_number == math.inf
    print(f"arm3: condition number {result.condition_number:.4g} along the default fourier path; "
          f"min_jerk in a plane: rank {planar.rank} of {planar.parameters}")


def test_best_seed_is_the_smallest_condition_number():
    robot = RobotModel("arm3")
    make = lambda seed: make_trajectory("fourier", "arm3", seed=seed)  # noqa: E731
    seed, condition, conditions = ex.best_seed(robot, make, range(4), step=0.05)
    assert sorted(conditions) == [0, 1, 2, 3] and len(set(conditions.values())) == 4
    assert condition == min(conditions.values()) == conditions[seed]
    assert condition == ex.excitation(robot, make(seed), 0.05).condition_number


def test_refusals():
    robot = RobotModel("arm3")
    with pytest.raises(ValueError, match=r"the path's joints \['x', 'phi'\] are not the robot's"):
        ex.excitation(robot, make_trajectory("tr_circle", "tr_robot"))
    with pytest.raises(ValueError, match="an endless path needs one"):
        ex.excitation(robot, make_trajectory("sines", "arm3"))
    with pytest.raises(ValueError, match=r"step must be in \(0, horizon = 5 s\], got 0.0"):
        ex.excitation(robot, make_trajectory("sines", "arm3"), step=0.0, horizon=5.0)


@pytest.mark.parametrize("config", ["arm_fourier", "ur5_fourier", "panda_fourier"])
def test_shipped_fourier_paths_excite_every_base_parameter(config, capsys):
    path = CONFIG / f"{config}.yaml"
    values = ros_parameters(path, "trajectory")
    g = Schedule.from_parameters(values).trajectory
    result = ex.excitation(RobotModel(values["model"]), g)
    assert result.rank == result.parameters and math.isfinite(result.condition_number)
    # the command line prints the same figure
    assert ex.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert f"condition number {result.condition_number:.4g} " in out
    assert f"rank {result.rank} of {result.parameters}" in out
    with capsys.disabled():
        print(f"\n{config}: condition number {result.condition_number:.4g} "
              f"(rank {result.rank}), limits used: "
              + "; ".join(f"{k} {np.round(v, 3).tolist()}" for k, v in g.usage.items()))


def test_command_line_seed_search(capsys):
    """--seeds K prints the best of seeds 0..K-1, as best_seed finds it."""
    path = CONFIG / "arm_fourier.yaml"
    assert ex.main([str(path), "--seeds", "3", "--step", "0.05"]) == 0
    robot, values = RobotModel("arm3"), ros_parameters(path, "trajectory")
    data = {k: v for k, v in values.items() if k in ("harmonics", "base_frequency", "margin")}
    seed, condition, _ = ex.best_seed(
        robot, lambda s: make_trajectory("fourier", "arm3", seed=s, **data), range(3), 0.05)
    assert (f"best of seeds 0..2: seed {seed}, condition number {condition:.4g}"
            in capsys.readouterr().out)
