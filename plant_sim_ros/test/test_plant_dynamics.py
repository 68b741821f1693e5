"""The simulated plants have the seeds' dynamics (report seed 002 equations as oracles)."""
import numpy as np
import pytest

from msgs_schema.robot_descriptions import ROBOT_NAMES, DescriptionError, model_path
from plant_sim_ros.plant import MassSchedule, MujocoPlant, SimulationDiverged

L = 0.75
A_TR = np.array([5.0, 2.5, 2.0 + 1.0 / 3.0])  # a1 = m1+m2+m3, a2 = m2+m3/2, a3 = m2+m3/3


def test_model_path_by_name_and_file(tmp_path):
    for name in ROBOT_NAMES:
        assert model_path(name).is_file()
    assert model_path(str(model_path("arm3"))) == model_path("arm3")
    with pytest.raises(DescriptionError, match="neither one of"):
        model_path("no_such_robot")


def test_tr_robot_mass_matrix_and_coriolis_match_report():
    plant = MujocoPlant("tr_robot")
    rng = np.random.default_rng(1)
    a1, a2, a3 = A_TR
    for _ in range(20):
        x, phi = rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)
        dx, dphi = rng.uniform(-3, 3, 2)
        plant.data.qpos[:] = [x, phi]
        plant.data.qvel[:] = [dx, dphi]
        import mujoco

        mujoco.mj_forward(plant.model, plant.data)
        M_report = np.array([[a1, -a2 * L * np.sin(phi)], [-a2 * L * np.sin(phi), a3 * L**2]])
        np.testing.assert_allclose(plant.mass_matrix(), M_report, rtol=0, atol=1e-9)
        coriolis_report = np.array([-a2 * L * np.cos(phi) * dphi**2, 0.0])
        np.testing.assert_allclose(plant.data.qfrc_bias, coriolis_report, rtol=0, atol=1e-9)


def test_rigid_xy_table_follows_coulomb_friction_law():
    """a1 phi1'' + a3 sign(phi1') = T1 while sliding; stuck while |T1| < a3 (stick-slip)."""
    a1, a3, a2, a4 = 3.7e-3, 0.447, 3.88e-4, 0.154
    plant = MujocoPlant("xy_table")
    torque = np.array([1.0, -0.5])
    for _ in range(100):
        plant.step(torque)
    v0 = plant.velocity.copy()
    for _ in range(100):
        plant.step(torque)
    accel = (plant.velocity - v0) / 0.1
    expected = np.array([(torque[0] - a3) / a1, (torque[1] + a4) / a2])
    np.testing.assert_allclose(accel, expected, rtol=1e-6)
    stuck = MujocoPlant("xy_table")
    for _ in range(1000):
        stuck.step(np.array([0.9 * a3, -0.9 * a4]))
    assert np.all(np.abs(stuck.position) < 1e-4)  # creep of the soft constraint: 4e-5 rad in 1 s


def test_flexible_table_spring_stores_half_k_deflection_squared():
    k = 25.0
    plant = MujocoPlant("xy_table_flexible", spring_stiffness=k,
                        initial_position=[0.3, -0.1, 0.0])
    _, potential = plant.energy()
    assert potential == pytest.approx(0.5 * k * 0.4**2, rel=1e-12)
    # the spring's torque pulls the two wheels together
    plant.model.dof_frictionloss[:] = 0.0
    plant.step(np.zeros(2))
    assert plant.velocity[0] < 0 < plant.velocity[1]


@pytest.mark.parametrize("name, q0, dq0", [
    ("tr_robot", [0.1, 0.5], [0.5, 2.0]),
    ("arm3", [0.3, -0.4, 0.8], [1.0, -1.0, 2.0]),
    ("xy_table_flexible", [0.0, 0.2, 0.0], [1.0, 0.0, 1.0]),
])
def test_energy_is_conserved_unforced_undamped(name, q0, dq0):
    """Every model integrates with RK4 at 1 ms (local error O(h^5)): the energy drift over 5 s
    stays below 1e-6 of the energy (measured 9e-10 for the arm, 1e-4 for the stiff shaft spring
    of the flexible table at k = 10, whose mode at 104 rad/s is the fastest motion here)."""
    plant = MujocoPlant(name, initial_position=q0, initial_velocity=dq0)
    plant.model.dof_frictionloss[:] = 0.0
    e0 = sum(plant.energy())
    drift = 0.0
    for _ in range(5000):
        plant.step(np.zeros(plant.n_actuators))
        drift = max(drift, abs(sum(plant.energy()) - e0))
    assert drift / e0 < (2e-4 if name == "xy_table_flexible" else 1e-6)


def test_damping_dissipates_and_payload_mass_follows_schedule():
    schedule = MassSchedule("payload", 2.0, 1.0, 0.5)
    plant = MujocoPlant("tr_robot", joint_damping=[0.0, 100.0], mass_schedule=schedule,
                        initial_velocity=[0.0, 2.0])
    kinetic0, _ = plant.energy()
    body = plant.model.body("payload").id
    for _ in range(3000):
        plant.step(np.zeros(2))
    assert plant.model.body_mass[body] == pytest.approx(2.0 + np.sin(0.5 * 3.0), abs=1e-12)
    kinetic, _ = plant.energy()
    assert kinetic < 1e-3 * kinetic0


def test_measurement_noise_and_quantisation():
    plant = MujocoPlant("arm3", initial_position=[0.1, 0.2, 0.3],
                        position_noise_std=[1e-3, 0.0, 0.0], encoder_resolution=[0.0, 0.0, 0.01])
    samples = np.array([plant.measured_position() for _ in range(4000)])
    assert samples[:, 0].std() == pytest.approx(1e-3, rel=0.05)
    assert np.all(samples[:, 1] == 0.2)
    np.testing.assert_allclose(samples[:, 2], 0.3, atol=1e-15)  # 0.3 is a multiple of 0.01
    plant.data.qpos[2] = 0.3049
    assert plant.measured_position()[2] == pytest.approx(0.30)


def test_effort_limits_clip_and_count_and_bad_efforts_are_refused():
    plant = MujocoPlant("tr_robot", effort_limit=[10.0, 5.0])
    plant.step(np.array([100.0, -1.0]))
    assert plant.clip_count == 1
    np.testing.assert_array_equal(plant.applied_effort, [10.0, -1.0])
    with pytest.raises(ValueError, match="finite"):
        plant.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="2 finite values"):
        plant.step(np.array([1.0]))
    with pytest.raises(ValueError, match="multiple of physics_dt"):
        MujocoPlant("tr_robot", control_period=0.0015, physics_dt=0.001)


def test_disturbance_acts_as_an_applied_effort_after_reset_and_changes():
    """The disturbance (MuJoCo's qfrc_applied, written when set and after a reset) moves the
    plant at zero effort as the same effort commanded does, after a reset as before it, and a
    change acts from the next step."""
    d = np.array([3.0, -0.5])
    disturbed, driven, free = (MujocoPlant("tr_robot", disturbance=d), MujocoPlant("tr_robot"),
                               MujocoPlant("tr_robot"))
    command = d[driven.actuated] / driven.model.actuator_gear[:, 0]
    for _ in range(2):
        for _ in range(50):
            disturbed.step(np.zeros(2))
            driven.step(command)
            free.step(np.zeros(2))
        np.testing.assert_allclose(disturbed.position, driven.position, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(disturbed.velocity, driven.velocity, rtol=1e-12, atol=1e-15)
        assert np.abs(disturbed.position - free.position).max() > 1e-4
        for plant in (disturbed, driven, free):
            plant.reset()
    disturbed.set_disturbance([0.0, 0.0])
    for _ in range(50):
        disturbed.step(np.zeros(2))
        driven.step(np.zeros(2))
    np.testing.assert_array_equal(disturbed.position, driven.position)


def test_control_period_holds_effort_over_substeps():
    """Holding tau over a 5 ms period of five 1 ms steps gives the same state as five held
    1 ms periods."""
    a = MujocoPlant("arm3", control_period=0.005, physics_dt=0.001)
    b = MujocoPlant("arm3", control_period=0.001, physics_dt=0.001)
    u = np.array([1.0, 50.0, -3.0])
    for _ in range(20):
        a.step(u)
        for _ in range(5):
            b.step(u)
    np.testing.assert_array_equal(a.position, b.position)
    assert a.time == pytest.approx(0.1) and b.time == pytest.approx(0.1)


def test_divergence_raises_and_restores_the_state_before_the_step():
    """1e6 N held on the TR-robot's slide (no effort limit) sends MuJoCo past mjMAXVAL within a
    few steps; MuJoCo alone would reset to qpos0 and t = 0 and step on. The plant raises with
    the state of before the step restored, and steps on from it."""
    plant = MujocoPlant("tr_robot", effort_limit=[np.inf, np.inf])
    states = []
    with pytest.raises(SimulationDiverged, match="diverged .*mjWARN_BAD"):
        for _ in range(100):
            states.append((plant.time, plant.steps, plant.position.copy(), plant.velocity.copy()))
            plant.step([1e6, 1e6])
    t, steps, q, dq = states[-1]
    assert 1 < len(states) < 100
    assert plant.time == t and plant.steps == steps
    np.testing.assert_array_equal(plant.position, q)
    np.testing.assert_array_equal(plant.velocity, dq)
    assert np.all(np.isfinite(plant.velocity)) and np.abs(plant.velocity).max() < 1e10
    plant.step([0.0, 0.0])  # zero effort from the restored state steps on
    assert plant.steps == steps + 1 and plant.time == pytest.approx(t + plant.control_period)
