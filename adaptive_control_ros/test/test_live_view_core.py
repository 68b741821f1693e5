"""live_view's ROS-free core: the JSON encoding of the layouts, the MuJoCo scene, the router's
choice of subprotocol and the servers' refusals."""
import json
import math
import re
import socket
from pathlib import Path

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterValue
from sensor_msgs.msg import JointState

from adaptive_control_ros.watching.live_scene import PathTrail, RobotScene, scene_update
from adaptive_control_ros.watching.live_schemas import RELAYED, to_json_bytes
from adaptive_control_ros.watching.live_servers import LiveServers, chosen_subprotocol
from msgs_schema import topics
from msgs_schema.robot_descriptions import ROBOT_NAMES
from msgs_schema.layouts import (CONTROLLER_STATE_FIELDS, Layout, SchemaError,
                                 controller_state_layout, reference_layout)

STATE = controller_state_layout(2, n_parameters=3, with_estimator=True)
VALUES = {"stamp": 0.125, "position_error": [1e-3, -2e-3], "velocity_error": [0.5, 0.25],
          "sliding_variable": [3.0, 4.0], "effort": [10.0, -7.5],
          "parameter_estimate": [5.0, 2.5, 2.3333333333333335], "gain": [],
          "gain_matrix_norm": [12.5], "prediction_error": [1e-9, 2e-9]}


def test_controller_state_fields_by_name_round_trip_through_json():
    relayed = RELAYED[topics.CONTROLLER_STATE]
    fields = json.loads(to_json_bytes(relayed.encode(STATE.encode(VALUES))))
    assert list(fields) == list(CONTROLLER_STATE_FIELDS)
    assert fields == VALUES  # every double exactly (JSON keeps the shortest repr)
    assert relayed.sim_time_ns(fields) == 125_000_000
    assert set(relayed.schema["properties"]) == set(CONTROLLER_STATE_FIELDS)
    assert relayed.schema["properties"]["stamp"] == {"type": "number"}
    assert relayed.schema["properties"]["effort"]["type"] == "array"


def test_reference_encoded_by_name():
    msg = reference_layout(2).encode({"stamp": 1.0, "position": [0.1, 0.2],
                                      "velocity": [1, 2], "acceleration": [3, 4]})
    assert RELAYED[topics.REFERENCE].encode(msg) == {
        "stamp": 1.0, "position": [0.1, 0.2], "velocity": [1.0, 2.0], "acceleration": [3.0, 4.0]}


def test_a_message_off_its_layout_is_refused_with_the_reason():
    relayed = RELAYED[topics.CONTROLLER_STATE]
    other = Layout((("stamp", 1), ("position_error", 2))).encode(
        {"stamp": 0.0, "position_error": [0, 0]})
    with pytest.raises(SchemaError, match="labels"):
        relayed.encode(other)
    bad = STATE.encode(dict(VALUES, effort=[math.nan, 0.0]))
    with pytest.raises(SchemaError, match="non-finite"):
        relayed.encode(bad)
    short = STATE.encode(VALUES)
    short.data = short.data[:-1]
    with pytest.raises(SchemaError, match="values where the layout has"):
        relayed.encode(short)


def test_joint_state_and_parameter_event_encoding():
    js = JointState(name=["x", "phi"], position=[0.5, 1.0], velocity=[0.0, 2.0], effort=[])
    js.header.stamp.sec, js.header.stamp.nanosec = 2, 500_000_000
    assert RELAYED[topics.JOINT_STATES].encode(js) == {
        "stamp": 2.5, "name": ["x", "phi"], "position": [0.5, 1.0], "velocity": [0.0, 2.0],
        "effort": []}
    js.velocity = [1.0]
    with pytest.raises(SchemaError, match="velocity has 1 values for 2 names"):
        RELAYED[topics.JOINT_STATES].encode(js)
    event = ParameterEvent(node="/controller", changed_parameters=[
        Parameter(name="kd", value=ParameterValue(type=8, double_array_value=[200.0, 300.0])),
        Parameter(name="law", value=ParameterValue(type=4, string_value="composite")),
        Parameter(name="gamma", value=ParameterValue(type=3, double_value=math.inf))])
    event.stamp.sec = 1
    fields = json.loads(to_json_bytes(RELAYED[topics.PARAMETER_EVENTS].encode(event)))
    assert fields == {"stamp": 1.0, "node": "/controller", "new": [], "deleted": [],
                      "changed": [{"name": "kd", "value": [200.0, 300.0]},
                                  {"name": "law", "value": "composite"},
                                  {"name": "gamma", "value": "inf"}]}


def test_arm3_tip_is_its_tool_site():
    scene = RobotScene("arm3")
    scene.pose(["q1", "q2", "q3"], [np.pi / 2, 0.0, 0.0])  # links along +x turned to +y
    np.testing.assert_allclose(scene.tip(), [0, 1.0, 0.4], atol=1e-12)


def test_tr_robot_scene_tip_is_the_payload_at_x_plus_l_cos_phi():
    scene = RobotScene("tr_robot")
    for x, phi in ((0.0, 0.0), (0.3, 1.0), (-0.2, -2.5)):
        scene.pose(["x", "phi"], [x, phi])
        np.testing.assert_allclose(scene.tip(), [x + 0.75 * np.cos(phi), 0.75 * np.sin(phi), 0],
                                   atol=1e-12)
    segments, marks = scene.skeleton()
    assert len(segments) == len(marks) == scene.model.nbody - 1
    # the reference path's tip leaves the current pose as it was
    before = scene.tip()
    np.testing.assert_allclose(scene.tip_at(["x", "phi"], [0.0, np.pi / 2]), [0, 0.75, 0],
                               atol=1e-12)
    np.testing.assert_array_equal(scene.tip(), before)


@pytest.mark.parametrize("model", ROBOT_NAMES)
def test_every_robot_scene_follows_its_joints(model):
    scene = RobotScene(model)
    names = list(scene.qpos_address)
    assert names  # every robot has hinge or slide joints
    home = (scene.data.xpos.copy(), scene.data.xquat.copy())
    scene.pose(names, [0.3] * len(names))
    moved = max(np.abs(scene.data.xpos - home[0]).max(), np.abs(scene.data.xquat - home[1]).max())
    assert np.all(np.isfinite(scene.tip())) and moved > 1e-3
    segments, _ = scene.skeleton()
    assert len(segments) == scene.model.nbody - 1


GEOMS = """<mujoco><worldbody>
  <geom name="floor" type="plane" size="0 0 0.1" rgba="0.5 0.5 0.5 1"/>
  <body name="link" pos="0 0 1">
    <joint name="q" type="hinge" axis="0 0 1"/>
    <geom name="box" type="box" pos="0.5 0 0" size="0.5 0.05 0.02" rgba="1 0 0 1"/>
    <geom name="rod" type="capsule" fromto="0 0 0 0 0.4 0" size="0.03" rgba="0 1 0 1"/>
    <geom name="ball" type="sphere" pos="1 0 0" size="0.1" rgba="0 0 1 0.5"/>
  </body>
</worldbody></mujoco>"""


def test_geoms_drawn_at_their_mujoco_poses(tmp_path):
    path = tmp_path / "geoms.xml"
    path.write_text(GEOMS)
    scene = RobotScene(str(path))
    scene.pose(["q"], [np.pi / 2])  # the link turned by 90 degrees about z
    prims = scene.geom_primitives()
    assert [p.kind for p in prims] == ["cube", "cube", "cylinder", "sphere", "sphere", "sphere"]
    floor, box, rod, rod_end_a, rod_end_b, ball = prims
    assert floor.size == (4.0, 4.0, 1e-3)  # an infinite plane drawn 4 m wide
    np.testing.assert_allclose(box.position, [0, 0.5, 1], atol=1e-12)
    np.testing.assert_allclose(box.size, [1.0, 0.1, 0.04])
    # the box's x axis now along world y: quaternion of a 90 degree turn about z
    np.testing.assert_allclose(box.quaternion, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)],
                               atol=1e-12)
    # the capsule from (0,0,0) to (0,0.4,0) in the link, now along world -x: a cylinder of
    # height 0.4 and a sphere at each end
    np.testing.assert_allclose(rod.position, [-0.2, 0, 1], atol=1e-12)
    np.testing.assert_allclose(rod.size, [0.06, 0.06, 0.4], atol=1e-12)
    ends = sorted([rod_end_a.position, rod_end_b.position])
    np.testing.assert_allclose(ends, [[-0.4, 0, 1], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(ball.position, [0, 1, 1], atol=1e-12)
    assert ball.size == (0.2, 0.2, 0.2) and ball.rgba == (0.0, 0.0, 1.0, 0.5)
    trail = PathTrail()
    for stamp, point in ((0.0, [0, 0, 0]), (0.1, [1, 0, 0]), (0.1, [1, 0, 0]), (0.05, [2, 0, 0])):
        trail.add(stamp, np.array(point))
    assert list(trail.points) == [(2.0, 0.0, 0.0)]  # a stamp back in time starts it again
    with_paths = scene_update(scene, 1_000_000, (trail, trail)).encode()
    assert len(with_paths) > len(scene_update(scene, 1_000_000, None).encode()) > 0


def test_router_picks_the_subprotocol_from_the_upgrade_request():
    def head(*protocols):
        lines = ["GET / HTTP/1.1", "Host: 127.0.0.1"]
        lines += [f"Sec-WebSocket-Protocol: {p}" for p in protocols]
        return ("\r\n".join(lines) + "\r\n\r\n").encode()

    assert chosen_subprotocol(head("foxglove.sdk.v1")) == "foxglove.sdk.v1"
    assert chosen_subprotocol(head("foxglove.websocket.v1")) == "foxglove.websocket.v1"
    assert chosen_subprotocol(head("foxglove.websocket.v1, foxglove.sdk.v1.1")) == "foxglove.sdk.v1"
    assert chosen_subprotocol(head("x", "foxglove.websocket.v1")) == "foxglove.websocket.v1"
    assert chosen_subprotocol(head("foxglove.sdk.v10")) is None
    assert chosen_subprotocol(head()) is None


def test_servers_refuse_an_unknown_subprotocol_and_a_taken_port():
    servers = LiveServers(port=0)
    try:
        with socket.create_connection(("127.0.0.1", servers.port), timeout=30) as s:
            s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                      b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                      b"Sec-WebSocket-Protocol: foxglove.websocket.v2\r\n\r\n")
            reply = b""
            while chunk := s.recv(4096):
                reply += chunk
        assert reply.startswith(b"HTTP/1.1 400")
        assert b"foxglove.sdk.v1 and foxglove.websocket.v1" in reply
        with pytest.raises(ValueError, match=f"cannot serve on 127.0.0.1:{servers.port}"):
            LiveServers(port=servers.port)
    finally:
        servers.close()


def test_shipped_foxglove_layout_plots_fields_live_view_serves():
    layout = json.loads((Path(__file__).resolve().parents[1] / "config" /
                         "foxglove_layout.json").read_text())
    panels = layout["configById"]
    paths = [p["value"] for c in panels.values() for p in c.get("paths", [])]
    assert any(p.startswith("/controller/state.position_error[") for p in paths)
    for path in paths:  # TOPIC.FIELD[INDEX], FIELD a property of the topic's schema
        topic, field = re.fullmatch(r"(/[\w/]+)\.(\w+)\[\d+\]", path).groups()
        assert field in RELAYED[topic].schema["properties"], path
    for config in panels.values():
        if "topicPath" in config:
            assert config["topicPath"] in RELAYED
    (scene,) = [c for name, c in panels.items() if name.startswith("3D!")]
    assert scene["topics"] == {"/scene": {"visible": True}} and scene["followTf"] == "world"

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(panels)
