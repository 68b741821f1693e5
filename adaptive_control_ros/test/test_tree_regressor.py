"""The one-pass regressor stack of a tree of 1-DOF joints (model/tree_regressor.py) against the
2n + 3 Pinocchio evaluations it replaces (issue 25), on random states and in closed loop."""
import numpy as np
import pinocchio as pin
import pytest

from adaptive_control_ros.build import build_law, build_plant, build_reference
from adaptive_control_ros.model.regressor import Regressor
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.model.tree_regressor import TreeModel
from adaptive_control_ros.runner import run_closed_loop

ROBOTS = ("tr_robot", "arm3", "xy_table", "ur5", "panda")


def _pinocchio_path(regressor: Regressor) -> Regressor:
    regressor.standard._tree = None
    return regressor


@pytest.mark.parametrize("robot", ROBOTS)
def test_tree_stack_equals_the_pinocchio_evaluations(robot):
    model = RobotModel(robot)
    tree, pinocchio = Regressor(model), _pinocchio_path(Regressor(model))
    assert tree.standard._tree is not None  # every packaged robot is a tree of 1-DOF joints
    rng = np.random.default_rng(7)
    for _ in range(25):
        q, dq, dq_r, ddq_r = rng.uniform(-2.5, 2.5, (4, model.n))
        expected = pinocchio.all(q, dq, dq_r, ddq_r).copy()
        got = tree.all(q, dq, dq_r, ddq_r)
        for r, name in enumerate(("Y_SL", "Yp", "Yg")):
            scale = max(1.0, np.abs(expected[r]).max())
            assert np.abs(got[r] - expected[r]).max() <= 1e-12 * scale, name
        # the standard stacks too (inertial and passive columns)
        assert np.allclose(tree.standard.stack, pinocchio.standard.stack, rtol=0,
                           atol=1e-12 * max(1.0, np.abs(pinocchio.standard.stack).max()))


def test_a_free_flyer_takes_the_pinocchio_path():
    model = pin.buildSampleModelHumanoid()  # free flyer and spherical joints: not 1-DOF
    assert not TreeModel(model).supported


@pytest.mark.parametrize("robot, law", [("ur5", "composite"), ("panda", "indirect")])
def test_closed_loop_unchanged_to_1e12(robot, law):
    """The law's trajectory with the one-pass stack equals the Pinocchio path's (q, effort,
    estimate, to 1e-12 of each one's largest magnitude) over 0.3 s of the fourier path."""
    values = {"controller": law, "model": robot, "kd": [5.0], "lam": [10.0],
              "a0_model_scale": 0.7, "estimator": "bgf", "p0": [1.0]}
    reference = build_reference({"trajectory": "fourier", "model": robot, "seed": 3})
    runs = []
    for tree in (True, False):
        built = build_law(values)
        if not tree:
            _pinocchio_path(built.regressor)
        plant = build_plant({"model": robot, "initial_position": list(reference(0.0)[0])})
        runs.append(run_closed_loop(plant, built, reference, 0.3))
    for field in ("q", "effort", "parameter_estimate"):
        a, b = getattr(runs[0], field), getattr(runs[1], field)
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max()), field
    assert np.abs(runs[0].parameter_estimate[-1] - runs[0].parameter_estimate[0]).max() > 1e-6
