"""Payload pick-up and drop as plant events: between the two the arm's dynamics are those of the
URDF with the payload's inertia appended to the tool frame (Pinocchio as the oracle)."""
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from msgs_schema.pinocchio_model import pinocchio_model
from msgs_schema.testing import rclpy_for_module
from plant_sim_ros.payload import Payload, inertia_matrix
from plant_sim_ros.plant import MujocoPlant

ros = pytest.fixture(scope="module")(rclpy_for_module)
PAYLOAD = dict(payload_mass=2.0, payload_com=[0.01, -0.02, 0.05],
               payload_inertia=[0.004, 0.005, 0.003, 0.0002, 0.0, -0.0001])


def _with_payload(arm, frame):
    """Pinocchio's model of ``arm`` with PAYLOAD rigidly appended to ``frame``."""
    model = pinocchio_model(arm)
    f = model.frames[model.getFrameId(frame)]
    I = inertia_matrix(PAYLOAD["payload_inertia"])
    inertia = pin.Inertia(PAYLOAD["payload_mass"], np.array(PAYLOAD["payload_com"]), I)
    model.appendBodyToJoint(f.parentJoint, inertia, f.placement)
    return model


def _bias(plant, q, v):
    plant.data.qpos[:], plant.data.qvel[:] = q, v
    mujoco.mj_forward(plant.model, plant.data)
    M = np.zeros((plant.n, plant.n))
    mujoco.mj_fullM(plant.model, plant.data, M)
    return M, plant.data.qfrc_bias.copy()


@pytest.mark.parametrize("arm, frame", [("ur5", "tool0"), ("panda", "panda_hand_tcp")])
def test_attached_payload_dynamics_equal_pinocchio_with_the_payload(arm, frame):
    plant = MujocoPlant.from_parameters({"model": arm, **PAYLOAD, "payload_attach_time": 0.0})
    assert plant.payload_frame == frame and plant.payload_attached
    heavy, plain = _with_payload(arm, frame), pinocchio_model(arm)
    hd, pd = heavy.createData(), plain.createData()
    rng = np.random.default_rng(25)
    for _ in range(10):
        q, v = rng.uniform(-1.5, 1.5, plant.n), rng.uniform(-1, 1, plant.n)
        M, bias = _bias(plant, q, v)
        M_pin = pin.crba(heavy, hd, q)
        np.testing.assert_allclose(M, np.triu(M_pin) + np.triu(M_pin, 1).T, rtol=0, atol=1e-9)
        np.testing.assert_allclose(bias, pin.rnea(heavy, hd, q, v, 0 * v), rtol=0, atol=1e-9)
        # the payload matters: 2 kg at the tool moves the gravity torques by newtons
        assert np.abs(bias - pin.rnea(plain, pd, q, v, 0 * v)).max() > 0.5


def _attached_while_falling(plant, twin, steps: int) -> list[bool]:
    """plant.payload_attached before each of ``steps`` unactuated steps of the plant and its
    payload-free twin."""
    attached = []
    for _ in range(steps):
        attached.append(plant.payload_attached)
        plant.step(np.zeros(6))
        twin.step(np.zeros(6))
    return attached


def test_pick_up_and_drop_at_their_sim_times():
    plant = MujocoPlant.from_parameters({"model": "ur5", **PAYLOAD, "payload_attach_time": 0.005,
                                         "payload_drop_time": 0.0105})
    twin = MujocoPlant.from_parameters({"model": "ur5"})
    attached = _attached_while_falling(plant, twin, 15)
    # on for the steps that start at 5, 6, ..., 10 ms; off again from the step of 11 ms
    assert attached == [False] * 5 + [True] * 6 + [False] * 4
    assert np.abs(plant.position - twin.position).max() > 1e-7  # it fell differently meanwhile
    plant.reset()
    assert not plant.payload_attached  # the events run again from t = 0
    plant.step(np.zeros(6))
    twin.reset()
    twin.step(np.zeros(6))
    np.testing.assert_array_equal(plant.position, twin.position)


def test_a_massless_payload_reads_attached_between_its_times():
    """payload_attached follows the events, not the body's mass: a 0 kg payload is attached
    from its pick-up to its drop (and moves nothing)."""
    plant = MujocoPlant.from_parameters({"model": "ur5", "payload_mass": 0.0,
                                         "payload_attach_time": 0.002, "payload_drop_time": 0.004})
    twin = MujocoPlant.from_parameters({"model": "ur5"})
    attached = _attached_while_falling(plant, twin, 6)
    assert attached == [False, False, True, True, False, False]
    np.testing.assert_array_equal(plant.position, twin.position)


def test_no_payload_leaves_the_trajectory_bit_for_bit():
    """The massless payload body changes nothing: with and without payload parameters."""
    a = MujocoPlant.from_parameters({"model": "panda", "initial_position": [0, -0.785, 0, -2.356, 0, 1.571, 0.785]})
    b = MujocoPlant.from_parameters({"model": "panda", **PAYLOAD, "payload_attach_time": -1.0,
                                     "initial_position": [0, -0.785, 0, -2.356, 0, 1.571, 0.785]})
    for effort in np.random.default_rng(3).uniform(-5, 5, (200, 7)):
        a.step(effort)
        b.step(effort)
    np.testing.assert_array_equal(a.position, b.position)


@pytest.mark.parametrize("values, reason", [
    ({"payload_mass": -1.0}, "payload_mass must be finite and >= 0"),
    ({"payload_inertia": [1.0, 1.0, 3.0]}, "not those of a body"),
    ({"payload_inertia": [1.0, 2.0]}, "1, 3 (ixx, iyy, izz) or 6"),
    ({"payload_com": [0.0, 0.1]}, "payload_com: 3 finite values"),
    ({"payload_attach_time": 2.0, "payload_drop_time": 1.0}, "must come after"),
    ({"payload_attach_time": -0.5}, "must be >= 0 (sim s) or -1"),
    ({"payload_frame": "hand"}, "payload_frame 'hand' is not a body"),
])
def test_bad_payload_refused_with_the_reason(values, reason):
    with pytest.raises(ValueError, match=reason.replace("(", r"\(").replace(")", r"\)")):
        MujocoPlant.from_parameters({"model": "ur5", **values})


def test_payload_default_is_none():
    assert Payload().event_times() == [] and not Payload().attached_at(10.0)


@pytest.mark.ros
def test_plant_node_payload_service_sets_the_pick_up_time_and_a_bad_payload_is_refused(ros):
    """~/attach_payload sets payload_attach_time to the sim time, through the parameter (so the
    bag's parameter events have it); an unphysical inertia set at run time is refused and the
    old value kept."""
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from std_srvs.srv import Trigger

    from msgs_schema.parameter_calls import call_again, call_until_taken, set_parameter
    from msgs_schema.testing import NodeProcess

    node = Node("payload_tester")
    with NodeProcess("plant_sim_ros", "plant_node",
                     ["--ros-args", "-p", "model:=ur5", "-p", "payload_mass:=2.0"]):
        attach = node.create_client(Trigger, "/plant/attach_payload")
        plant = AsyncParameterClient(node, "plant")
        assert attach.wait_for_service(timeout_sec=60) and plant.wait_for_services(timeout_sec=60)

        def held(name):  # (parameter_calls: sent again if the answer is lost)
            got = call_again(node, lambda: plant.get_parameters([name]), 30, "get_parameters")
            return got.values[0]

        assert held("payload_attach_time").double_value == -1.0  # never, until attached
        answer = call_until_taken(node, lambda: attach.call_async(Trigger.Request()),
                                  lambda: held("payload_attach_time").double_value == 0.0, 30,
                                  "attach_payload")
        assert answer is None or (answer.success
                                  and answer.message == "payload_attach_time = 0.000000 s")
        assert held("payload_attach_time").double_value == 0.0
        bad = Parameter("payload_inertia", Parameter.Type.DOUBLE_ARRAY, [1.0, 1.0, 3.0])
        successful, reason = set_parameter(node, plant, bad.name,
                                           bad.to_parameter_msg().value, 30)
        assert not successful and "not those of a body" in reason
        assert list(held("payload_inertia").double_array_value) == [0.0]
    node.destroy_node()
