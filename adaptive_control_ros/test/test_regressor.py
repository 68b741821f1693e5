"""The regressor from the MJCF: Slotine-Li identity, base parameters, seed maps, prediction model.

Oracles: Pinocchio's rnea and Christoffel C (computeCoriolisMatrix), MuJoCo's inverse dynamics
and passive forces, and the report's hand-derived TR-robot regressor (appendix B).
"""
from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from adaptive_control_ros.laws.adaptive import IndirectGains, IndirectLaw
from adaptive_control_ros.model.regressor import FilteredRegressor, Regressor, parameter_names
from adaptive_control_ros.model.robot_model import RobotModel
from adaptive_control_ros.runner import run_closed_loop
from plant_sim_ros.plant import MujocoPlant
from trajectory_ros.generators import make_trajectory

# A robot that is none of the seeds': two links under gravity with armature, joint damping and
# joint springs (each kind of column the regressor adds).
SPRING_ARM = """<mujoco model="spring_arm">
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4"><flag contact="disable"/></option>
  <worldbody>
    <body name="link1">
      <joint name="j1" type="hinge" axis="0 1 0" damping="0.3" armature="0.05"
             stiffness="4" springref="0.2"/>
      <inertial pos="0.2 0.01 0" mass="2" diaginertia="0.002 0.03 0.03"/>
      <body name="link2" pos="0.4 0 0">
        <joint name="j2" type="slide" axis="1 0 0" damping="0.1" stiffness="30" springref="-0.05"/>
        <inertial pos="0.1 0 0.02" mass="1" diaginertia="0.001 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="j1"/><motor joint="j2"/></actuator>
</mujoco>"""

MODELS = ["arm3", "tr_robot", "xy_table", "xy_table_flexible", "spring_arm"]


@pytest.fixture(scope="module")
def spring_arm(tmp_path_factory):
    path = tmp_path_factory.mktemp("models") / "spring_arm.xml"
    path.write_text(SPRING_ARM)
    return path


def _robot(name, spring_arm):
    return RobotModel(spring_arm if name == "spring_arm" else name)


def _states(n, count=8, seed=3):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-2.0, 2.0, (4, n)) for _ in range(count)]


def _coulomb(robot, reg, dq):
    """Coulomb torques of the MJCF's frictionloss (MuJoCo's inverse dynamics leaves them out
    when frictionloss constraints are disabled)."""
    out = np.zeros(robot.n)
    joints = reg.standard.columns.coulomb
    out[joints] = robot.mj_model.dof_frictionloss[joints] * np.sign(dq[joints])
    return out


@pytest.mark.parametrize("name", MODELS)
def test_slotine_li_regressor_equals_inverse_dynamics(name, spring_arm):
    """Y(q, q', q', q'') a = rnea = MuJoCo inverse dynamics (armature, damping, springs and
    friction included) to 1e-9, in base and, where the seed has one, in seed parameters."""
    robot = _robot(name, spring_arm)
    m = robot.mj_model
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    d = mujoco.MjData(m)
    for parameterisation in ("base", "seed") if name in ("tr_robot", "xy_table") else ("base",):
        reg = Regressor(robot, parameterisation=parameterisation)
        a = reg.model_parameters()
        for q, dq, _, ddq in _states(robot.n):
            d.qpos[:], d.qvel[:], d.qacc[:] = q, dq, ddq
            mujoco.mj_inverse(m, d)
            tau = reg.slotine_li(q, dq, dq, ddq) @ a
            scale = max(1.0, np.abs(d.qfrc_inverse).max())
            assert np.abs(tau - _coulomb(robot, reg, dq) - d.qfrc_inverse).max() < 1e-9 * scale
            passive = d.qfrc_passive.copy()  # damping and springs at (q, q')
            rnea = pin.rnea(robot.model, robot.data, q, dq, ddq)  # armature included
            assert np.abs(tau - _coulomb(robot, reg, dq) + passive - rnea).max() < 1e-9 * scale


@pytest.mark.parametrize("name", MODELS)
def test_christoffel_identity_and_prediction_regressors(name, spring_arm):
    """With q_r' != q': Y_SL a = M q_r'' + C(q, q') q_r' + g + passive, C Pinocchio's Christoffel
    form; Yp a = M q'; Yg a = g - C^T q' + passive, i.e. tau - d/dt(M q'), all to 1e-9."""
    robot = _robot(name, spring_arm)
    m = robot.mj_model
    d = mujoco.MjData(m)
    reg = Regressor(robot)
    a = reg.model_parameters()
    for q, dq, dq_r, ddq_r in _states(robot.n):
        d.qpos[:], d.qvel[:] = q, dq
        mujoco.mj_forward(m, d)
        passive = _coulomb(robot, reg, dq) - d.qfrc_passive  # friction, damping, springs
        C = pin.computeCoriolisMatrix(robot.model, robot.data, q, dq)
        g = pin.computeGeneralizedGravity(robot.model, robot.data, q)
        M = robot.mass_matrix(q)
        expected = M @ ddq_r + C @ dq_r + g + passive
        scale = max(1.0, np.abs(expected).max())
        Y_sl = reg.slotine_li(q, dq, dq_r, ddq_r).copy()
        assert np.abs(Y_sl @ a - expected).max() < 1e-9 * scale
        Y, Yp, Yg = reg.all(q, dq, dq_r, ddq_r)
        assert np.abs(Y - Y_sl).max() < 1e-12 * max(1.0, np.abs(Y_sl).max())
        assert np.abs(Yp @ a - M @ dq).max() < 1e-9 * scale
        assert np.abs(Yg @ a - (g - C.T @ dq + passive)).max() < 1e-9 * scale


def test_tr_robot_seed_regressor_is_the_reports():
    """The seed-parameter regressor of tr_robot.xml equals the report's hand-derived one
    (appendix B): Y = [[x_r'', -l sin(phi) phi_r'' - l cos(phi) phi' phi_r', 0],
                       [0, -l sin(phi) x_r'', l^2 phi_r'']]."""
    reg = Regressor(RobotModel("tr_robot"), parameterisation="seed")
    l = 0.75
    for q, dq, dq_r, ddq_r in _states(2):
        phi, dphi = q[1], dq[1]
        expected = np.array([
            [ddq_r[0], -l * np.sin(phi) * ddq_r[1] - l * np.cos(phi) * dphi * dq_r[1], 0.0],
            [0.0, -l * np.sin(phi) * ddq_r[0], l * l * ddq_r[1]],
        ])
        assert np.abs(reg.slotine_li(q, dq, dq_r, ddq_r) - expected).max() < 1e-12


def test_base_parameters_map_to_the_reports():
    """TR-robot: a = [5, 2.5, 2.333] (a1 = m1 + m2 + m3, a2 = m x / l, a3 = Izz / l^2); rigid
    XY-table: [3.7e-3, 3.88e-4, 0.447, 0.154] with the friction columns; readable names."""
    tr = Regressor(RobotModel("tr_robot"), parameterisation="seed")
    assert tr.names == ("a1", "a2", "a3")
    assert np.allclose(tr.model_parameters(), [5.0, 2.5, 7.0 / 3.0], rtol=0, atol=1e-12)
    tr_base = Regressor(RobotModel("tr_robot"))
    # the payload's off-axis first moment my_phi is zero-valued and still a base parameter
    assert tr_base.names == ("m_x + m_phi", "mx_phi", "my_phi", "Izz_phi")
    assert np.allclose(tr_base.model_parameters(), [5.0, 1.875, 0.0, 1.3125], atol=1e-12)
    xy = Regressor(RobotModel("xy_table"), parameterisation="seed")
    assert np.allclose(xy.model_parameters(), [3.7e-3, 3.88e-4, 0.447, 0.154], rtol=1e-12, atol=0)
    assert parameter_names(RobotModel("xy_table")) == ("Izz_phi1", "Izz_phi3", "coulomb_phi1", "coulomb_phi3")
    # later links regrouped onto earlier ones (Khalil-style), armature with its link
    arm3 = parameter_names(RobotModel("arm3"))
    assert arm3[:2] == ("Izz_q1 + Izz_q2 + 0.25 m_q3 + Izz_q3 + armature_q1", "mx_q2 + 0.5 m_q3")
    flexible = parameter_names(RobotModel("xy_table_flexible"))
    assert "stiffness_x_shaft" in flexible and len(flexible) == 7


@pytest.mark.parametrize("name", MODELS)
def test_base_regressor_has_full_column_rank(name, spring_arm):
    """Stacked over fresh random states, the base regressor has rank p (condition number of
    its unit-norm columns measured 1.3 to 16 on the five models), and it reproduces the
    standard one: Y_std pi = Y_base B pi."""
    robot = _robot(name, spring_arm)
    reg = Regressor(robot)
    rows, full = [], []
    pi = reg.standard.parameters()
    for q, dq, dq_r, ddq_r in _states(robot.n, count=40, seed=11):
        rows.append(reg.slotine_li(q, dq, dq_r, ddq_r).copy())
        full.append(reg.standard.slotine_li(q, dq, dq_r, ddq_r) @ pi)
    Y = np.vstack(rows)
    s = np.linalg.svd(Y / np.linalg.norm(Y, axis=0), compute_uv=False)
    assert np.linalg.matrix_rank(Y) == reg.p
    assert s[0] / s[-1] < 100
    assert np.allclose(Y @ reg.model_parameters(), np.concatenate(full), rtol=0, atol=1e-9)


def test_seed_parameterisation_refused_where_the_seeds_have_none():
    with pytest.raises(ValueError, match="no seed parameterisation for model 'arm3'"):
        Regressor(RobotModel("arm3"), parameterisation="seed")
    with pytest.raises(ValueError, match="friction 'dry' is not one of"):
        Regressor(RobotModel("arm3"), friction="dry")


def test_friction_options_and_coulomb_band():
    """friction='viscous+coulomb' adds both columns on every joint; the band replaces sign(q')
    by a ramp: at q' = band/2 the Coulomb column is 0.5."""
    robot = RobotModel("tr_robot")
    reg = Regressor(robot, friction="viscous+coulomb", coulomb_band=0.2)
    assert reg.names[-4:] == ("viscous_x", "viscous_phi", "coulomb_x", "coulomb_phi")
    Y = reg.slotine_li(np.zeros(2), np.array([0.1, -1.0]), np.zeros(2), np.zeros(2))
    assert np.allclose(Y[:, -4:], [[0.1, 0, 0.5, 0], [0, -1.0, 0, -1.0]])


def test_filtered_prediction_is_consistent_in_closed_loop():
    """On the TR-robot circle with the true parameters held (k1 = 0), the prediction error
    e = W a - y of the sampled filters stays below 2e-5 of the filtered effort (measured
    2.3e-6: the triangle-hold filter of W against the exact filter of the held effort)."""
    robot = RobotModel("tr_robot")
    gains = IndirectGains(parameterisation="seed", a0=(5.0, 2.5, 7.0 / 3.0), k1=0.0)
    law = IndirectLaw(robot, gains, 1e-3)
    errors, efforts = [], []

    class Recorder:
        def __getattr__(self, name):
            return getattr(law, name)

        def compute(self, *args):
            u = law.compute(*args)
            errors.append(np.abs(law.prediction_error).max())
            efforts.append(np.abs(law.filter.y).max())
            return u

    plant = MujocoPlant("tr_robot", initial_position=[0.3 - 0.75 * np.sqrt(3) / 2, np.pi / 6])
    run_closed_loop(plant, Recorder(), make_trajectory("tr_circle", "tr_robot"), 2.0)
    assert max(errors) < 2e-5 * max(efforts)


def test_filter_starts_consistently_from_a_moving_state():
    """From any state, W = 0 and y = 0 at the first sample (F[Yp] = Yp, F[Yg] = 0)."""
    f = FilteredRegressor(2, 3, lambda_f=10.0, dt=1e-3)
    Yp, Yg = np.arange(6.0).reshape(2, 3), np.ones((2, 3))
    W, y = f.update(Yp, Yg, np.array([3.0, -1.0]))
    assert np.all(W == 0) and np.all(y == 0)
    W, y = f.update(Yp, Yg, np.array([3.0, -1.0]))
    assert np.allclose(y, (1 - np.exp(-0.01)) * np.array([3.0, -1.0]))
