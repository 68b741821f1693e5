"""live_view: the running graph live in Foxglove (or Lichtblick): plots and the robot in 3-D.

A Foxglove WebSocket server on ``ws://host:port`` (default ``ws://127.0.0.1:8765``) speaking both
``foxglove.sdk.v1`` and ``foxglove.websocket.v1`` (``live_servers``). It relays, as JSON with a
JSON schema per channel (``live_schemas``: each labelled field of a layout a named field),
``/joint_states``, ``/reference``, ``/controller/state``, ``/plant/status``,
``/observer/joint_states`` and ``/parameter_events`` (the ``topics`` parameter), and on
``/scene`` a ``foxglove.SceneUpdate`` of the ``model``'s geoms and skeleton at the latest joint
state (at ``rate``) with the reference and achieved tip paths (once every ``PATHS_PERIOD_S``)
(``live_scene``); a model with meshes (the URDF arms) also gets ``/scene_transforms``, a
``foxglove.FrameTransforms`` of each mesh's frame at every scene update, the triangles coming
with the paths.

Bounded rate: each loop topic is subscribed best effort with depth 1 as raw bytes by a
``NewestSample`` that no executor dispatches; a steady timer at ``rate`` Hz takes the newest
sample of each topic that has a new one, deserialises, encodes and sends it (and the scene). So
the bridge does ``rate`` x topics takes and encodings a second whatever the loop's rate (with a
callback per message it spent 60 % of its CPU, 0.11 cores, dispatching 1400 messages a second),
and, being best effort, never makes a reliable writer of the loop wait for it. Parameter events
are kept (up to ``PARAMETER_EVENT_BACKLOG`` between two ticks) and each sent.

Every channel's log time is sim time: a message's stamp, and for a parameter event (whose stamp
is its node's clock, wall time for nodes without use_sim_time) the latest sim time relayed, so
Foxglove's timeline and plots run in sim seconds.

Read-only: the servers advertise no capability, so a viewer cannot publish, call services or set
parameters. Bound to 127.0.0.1 unless ``host`` says otherwise (a warning then: anyone who reaches
that address sees the run). Messages that do not match their layout are dropped and counted.
"""
from __future__ import annotations

import ipaddress
import sys
import time
from collections import deque

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.type_support import check_is_valid_msg_type
from rcl_interfaces.msg import ParameterEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import rclpy_compat, topics
from msgs_schema.layouts import SchemaError
from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.runtime import run_node
from msgs_schema.validation import DROP_REPORT_S, DropCounter
from msgs_schema.robot_descriptions import MODEL_HELP, model_error

from .live_scene import PathTrail, RobotScene, frame_transforms, scene_update
from .live_schemas import RELAYED, to_json_bytes
from .live_servers import LiveServers

SCENE_TOPIC = "/scene"
TRANSFORMS_TOPIC = "/scene_transforms"
"""foxglove.FrameTransforms of the mesh frames (models with meshes: the URDF arms)."""
PATHS_PERIOD_S = 1.0
"""Wall seconds between two sends of the paths in the scene (the robot goes at ``rate``): the two
full paths are 117 kB and take 14 ms to build and encode (measured here), 0.4 cores at 30 Hz;
the robot alone is 0.4 kB and 0.15 ms."""
PARAMETER_EVENT_BACKLOG = 1000
MESSAGE_TYPES = {"sensor_msgs/msg/JointState": JointState,
                 "std_msgs/msg/Float64MultiArray": Float64MultiArray,
                 "rcl_interfaces/msg/ParameterEvent": ParameterEvent}
NEWEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.BEST_EFFORT)
"""Loop topics: the newest sample only, best effort (matches the reliable LOOP publishers)."""
EVENTS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PARAMETER_EVENT_BACKLOG,
                    reliability=ReliabilityPolicy.RELIABLE)


class NewestSample:
    """A raw subscription that no executor dispatches: ``take()`` returns the bytes of the
    newest sample not taken yet (best effort, depth 1: the middleware keeps only the newest), or
    None. So a loop topic costs live_view nothing per message, only one take per tick. (rclpy's
    own subscription object, made as ``Node.create_subscription`` makes it but not registered
    with the node, so the executor never sees it: ``rclpy_compat.unregistered_subscription``.)"""

    def __init__(self, node: Node, msg_type, topic: str):
        check_is_valid_msg_type(msg_type)  # imports the type support
        self.msg_type = msg_type
        self.handle = rclpy_compat.unregistered_subscription(node, msg_type, topic, NEWEST)
        self.topic_name = self.handle.get_topic_name()

    def take(self) -> bytes | None:
        taken = rclpy_compat.take(self)
        return None if taken is None else taken[0]

    def destroy(self) -> None:
        rclpy_compat.destroy_unregistered(self.handle)


def _known_topics(values) -> str | None:
    unknown = [t for t in values if t not in RELAYED]
    if unknown:
        return f"topics: {', '.join(unknown)} not relayable; choose from {', '.join(RELAYED)}"
    return None


def _host_error(host: str) -> str | None:
    return None if host.strip() else "host: empty (127.0.0.1 serves this machine only)"


SPECS = (
    ParameterSpec("host", "string", "127.0.0.1", "address to serve on (127.0.0.1: this machine"
                  " only; 0.0.0.0 exposes the run to the network)", read_only=True,
                  check=_host_error),
    ParameterSpec("port", "integer", 8765, "TCP port of ws://host:port (0: any free port, logged)",
                  low=0, high=65535, read_only=True),
    ParameterSpec("topics", "string_array", list(RELAYED), "topics relayed (remappable)",
                  read_only=True, check=_known_topics),
    ParameterSpec("rate", "double", 30.0, "messages per second at most on each channel [Hz]",
                  low=0.1, high=1000.0, read_only=True),
    ParameterSpec("scene", "bool", True, "publish the robot as a 3-D scene on /scene (posed by"
                  " the relayed /joint_states)", read_only=True),
    ParameterSpec("model", "string", "tr_robot", "the model drawn in the scene, the "
                  "plant's: " + MODEL_HELP, read_only=True, check=model_error),
)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class LiveView(Node):
    def __init__(self):
        super().__init__("live_view")
        self.params = p = ParameterSet(self, SPECS)
        self.scene = RobotScene(p["model"]) if p["scene"] else None
        self.reference_path, self.achieved_path = PathTrail(), PathTrail()
        self.servers = LiveServers(p["host"], p["port"])
        self.dropped = DropCounter(self.get_logger().warning, "messages")
        self.sent = {t: 0 for t in p["topics"]}
        self.channels, self.samplers = {}, {}
        self._events = deque(maxlen=PARAMETER_EVENT_BACKLOG)
        for topic in p["topics"]:
            relayed = RELAYED[topic]
            kind = MESSAGE_TYPES[topics.TOPIC_TYPES[topic]]
            if topic == topics.PARAMETER_EVENTS:
                sub = self.create_subscription(kind, topic, self._keep_event, EVENTS, raw=True)
            else:
                sub = self.samplers[topic] = NewestSample(self, kind, topic)
            # the channel has the topic's name after remapping (-r /joint_states:=/x: channel /x)
            self.channels[topic] = self.servers.add_channel(
                sub.topic_name, relayed.schema_name, "jsonschema", relayed.schema_text().encode(),
                "json")
        if self.scene is not None:
            from foxglove.messages import SceneUpdate
            schema = SceneUpdate.get_schema()
            self.scene_channel = self.servers.add_channel(
                SCENE_TOPIC, schema.name, schema.encoding, schema.data, "protobuf")
            self.sent[SCENE_TOPIC] = 0
            self.transforms_channel = None
            if self.scene.mesh_geoms:
                from foxglove.messages import FrameTransforms
                schema = FrameTransforms.get_schema()
                self.transforms_channel = self.servers.add_channel(
                    TRANSFORMS_TOPIC, schema.name, schema.encoding, schema.data, "protobuf")
                self.sent[TRANSFORMS_TOPIC] = 0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / p["rate"], self._tick, clock=steady)
        self.create_timer(DROP_REPORT_S, self.dropped.flush, clock=steady)
        self._last_names: list[str] = []  # joint order of the references (the states')
        self._scene_pending, self._scene_stamp_ns, self._next_paths = False, 0, 0.0
        self._sim_ns = 0  # the latest sim time relayed [ns]: the log time of parameter events
        if not is_loopback(p["host"]):
            self.get_logger().warning(
                f"serving on {p['host']}, not loopback: whoever reaches it sees the run")
        self.get_logger().info(
            f"Foxglove: {self.servers.url} (foxglove.sdk.v1, foxglove.websocket.v1), read-only;"
            f" {', '.join(c.topic for c in self.channels.values())}"
            f"{' and ' + SCENE_TOPIC if self.scene else ''}"
            f" at <= {p['rate']:g} Hz each")

    def _keep_event(self, data: bytes) -> None:
        self._events.append(data)

    # -- the timer: newest sample of each topic out ----------------------------------------------
    def _tick(self) -> None:
        for topic, sampler in self.samplers.items():
            data = sampler.take()
            if data is not None:
                self._relay(topic, data)
        while self._events:
            self._relay(topics.PARAMETER_EVENTS, self._events.popleft())
        if self.scene is not None and self._scene_pending:
            self._send_scene()
        self.servers.flush()

    def _relay(self, topic: str, data: bytes) -> None:
        relayed = RELAYED[topic]
        try:
            msg = deserialize_message(data, MESSAGE_TYPES[topics.TOPIC_TYPES[topic]])
            fields = relayed.encode(msg)
        except (SchemaError, ValueError, TypeError) as err:
            return self.dropped.drop(f"{topic}: {err}")
        if topic == topics.PARAMETER_EVENTS:  # stamped by each node's clock, often wall time
            stamp_ns = self._sim_ns
        else:
            stamp_ns = self._sim_ns = relayed.sim_time_ns(fields)
        self.servers.log(self.channels[topic], to_json_bytes(fields), stamp_ns)
        self.sent[topic] += 1
        if self.scene is None:
            return None
        if topic == topics.JOINT_STATES and fields["position"]:
            self._last_names = fields["name"]
            self.scene.pose(fields["name"], fields["position"])
            self.achieved_path.add(fields["stamp"], self.scene.tip())
            self._scene_stamp_ns, self._scene_pending = stamp_ns, True
        elif topic == topics.REFERENCE and len(fields["position"]) == len(self._last_names):
            self.reference_path.add(fields["stamp"],
                                    self.scene.tip_at(self._last_names, fields["position"]))
        return None

    def _send_scene(self) -> None:
        now = time.monotonic()
        with_paths = now >= self._next_paths
        if with_paths:
            self._next_paths = now + PATHS_PERIOD_S
        update = scene_update(self.scene, self._scene_stamp_ns,
                              (self.reference_path, self.achieved_path) if with_paths else None)
        self.servers.log(self.scene_channel, update.encode(), self._scene_stamp_ns)
        self.sent[SCENE_TOPIC] += 1
        if self.transforms_channel is not None:
            transforms = frame_transforms(self.scene, self._scene_stamp_ns)
            self.servers.log(self.transforms_channel, transforms.encode(), self._scene_stamp_ns)
            self.sent[TRANSFORMS_TOPIC] += 1
        self._scene_pending = False

    def destroy_node(self):
        self.get_logger().info(f"relayed {self.sent}")
        self.dropped.flush()
        self.servers.close()
        for sampler in self.samplers.values():
            sampler.destroy()
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(LiveView, args)


if __name__ == "__main__":
    sys.exit(main())
