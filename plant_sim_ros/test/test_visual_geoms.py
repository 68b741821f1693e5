"""The models' visual geoms change nothing of the dynamics: each model with its geoms and lights
deleted (MuJoCo's MjSpec) gives the same trajectory under the same efforts, to 1e-12; the
geoms are contact-free, in group 1 and mass-free; Pinocchio reads the same inertias."""
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from msgs_schema.robot_descriptions import MJCF_ROBOTS, model_path
from plant_sim_ros.plant import MujocoPlant

STEPS = 1500


def stripped_model_file(name, tmp_path):
    """The MJCF of ``name`` without any geom or light, written to a file."""
    spec = mujoco.MjSpec.from_file(str(model_path(name)))
    for geom in list(spec.geoms):
        spec.delete(geom)
    for light in list(spec.lights):
        spec.delete(light)
    path = tmp_path / f"{name}_bare.xml"
    path.write_text(spec.to_xml())
    return path


@pytest.mark.parametrize("name", MJCF_ROBOTS)
def test_every_model_has_contact_free_mass_free_visual_geoms(name):
    model = mujoco.MjModel.from_xml_path(str(model_path(name)))
    moving = [b for b in range(1, model.nbody) if model.body_dofnum[b] > 0]
    assert moving and all(b in model.geom_bodyid for b in moving), "a moving body has no geom"
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    assert np.all(model.geom_group == 1)
    assert model.nlight > 0
    spec = mujoco.MjSpec.from_file(str(model_path(name)))
    assert all(g.density == 0 for g in spec.geoms)  # mass-free even without the <inertial>s


@pytest.mark.parametrize("name", MJCF_ROBOTS)
def test_trajectory_equals_the_model_without_geoms(name, tmp_path):
    bare_path = stripped_model_file(name, tmp_path)
    bare = mujoco.MjModel.from_xml_path(str(bare_path))
    assert bare.ngeom == 0 and bare.nlight == 0
    dressed = MujocoPlant(name)
    plain = MujocoPlant(bare_path)
    np.testing.assert_array_equal(dressed.model.body_mass, plain.model.body_mass)
    np.testing.assert_array_equal(dressed.model.body_inertia, plain.model.body_inertia)
    np.testing.assert_array_equal(dressed.model.body_ipos, plain.model.body_ipos)
    efforts = np.random.default_rng(16).uniform(-1, 1, (STEPS, dressed.n_actuators))
    scale = {"xy_table": 1.0, "xy_table_flexible": 1.0}.get(name, 20.0)
    for effort in efforts * scale:
        dressed.step(effort)
        plain.step(effort)
    assert np.max(np.abs(dressed.position)) > 1e-3  # the robot moved
    np.testing.assert_allclose(dressed.position, plain.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dressed.velocity, plain.velocity, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", MJCF_ROBOTS)
def test_pinocchio_reads_the_inertias_of_the_model_without_geoms(name, tmp_path):
    dressed = pin.buildModelFromMJCF(str(model_path(name)))
    bare = pin.buildModelFromMJCF(str(stripped_model_file(name, tmp_path)))
    assert dressed.nq == bare.nq and list(dressed.names) == list(bare.names)
    for a, b in zip(dressed.inertias, bare.inertias):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
