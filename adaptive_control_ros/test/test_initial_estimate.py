"""a0_model_scale: the initial estimate from the controller model's own parameters (the URDF's
or MJCF's inertials), so that computed torque on a new robot is not a PD until a0 is typed."""
import numpy as np
import pytest

from adaptive_control_ros.build import GainsRefused, build_law
from adaptive_control_ros.model.regressor import Regressor
from adaptive_control_ros.model.robot_model import RobotModel


@pytest.mark.parametrize("model", ["ur5", "arm3"])
def test_scaled_model_parameters_are_the_initial_estimate(model):
    robot = RobotModel(model)
    a_model = Regressor(robot).model_parameters()
    assert np.abs(a_model).max() > 0.1
    law = build_law({"controller": "direct", "model": model, "kd": [20.0],
                     "a0_model_scale": 0.7}, robot)
    np.testing.assert_allclose(law.parameter_estimate, 0.7 * a_model, rtol=0, atol=1e-12)
    given = build_law({"controller": "direct", "model": model, "kd": [20.0],
                       "a0": (0.7 * a_model).tolist()}, robot)
    q, dq = np.full(robot.n, 0.3), np.full(robot.n, -0.2)
    zeros = np.zeros(robot.n)
    np.testing.assert_array_equal(law.compute(q, dq, zeros, zeros, zeros, zeros),
                                  given.compute(q, dq, zeros, zeros, zeros, zeros))
    ctc = build_law({"controller": "computed_torque", "model": model, "kd": [20.0],
                     "a0_model_scale": 1.0}, robot)
    np.testing.assert_allclose(ctc.parameter_estimate, a_model, rtol=0, atol=1e-12)


def test_bounds_apply_to_the_scaled_estimate():
    with pytest.raises(GainsRefused, match="a0: the initial estimate lies outside"):
        build_law({"controller": "direct", "model": "ur5", "kd": [20.0], "a0_model_scale": 1.0,
                   "upper": [0.0]})
