"""live_view beside a running lockstep graph (TR-robot, composite law), recorded by bag_recorder:
a viewer per Foxglove subprotocol connects to the same URL — foxglove.sdk.v1 (Python
`websockets`, as current Foxglove) and foxglove.websocket.v1 (Foxglove's own
`@foxglove/ws-protocol` 0.8 client under node, as Lichtblick and older Foxglove Studio) — sees
every channel advertised with its schema, subscribes to /controller/state, and receives messages
whose named fields equal, value for value, the bag's /controller/state of the same stamp.
"""
import json
import shutil
import socket
import struct
import subprocess
import threading
import time
from pathlib import Path

import pytest

from adaptive_control_ros.watching.live_schemas import RELAYED
from msgs_schema import topics
from msgs_schema.layouts import CONTROLLER_STATE_FIELDS
from msgs_schema.testing import NodeProcess, require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
JS_DIR = ROOT / "tests" / "js"
DURATION = 1.5
WAIT = 90.0
MESSAGES = 3
"""/controller/state messages each viewer must receive (at rate 20 Hz a run of a few wall
seconds gives tens)."""
SCENE_TOPIC = "/scene"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, what: str, timeout: float = WAIT, logs=(), alive=()) -> None:
    """Until ``condition()``; fails after ``timeout`` s or once a process of ``alive`` exited,
    with the tails of ``logs``."""
    deadline = time.monotonic() + timeout
    while not condition():
        exited = [p.cmd[0] for p in alive if p.proc.poll() is not None]
        if time.monotonic() > deadline or exited:
            what += f" (exited: {exited})" if exited else ""
            text = "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in logs if p.exists())
            raise AssertionError(f"{what} within {timeout} s\n{text}")
        time.sleep(0.05)


class SdkViewer:
    """A foxglove.sdk.v1 viewer (Python websockets): keeps the advertised channels, subscribes
    to ``wanted`` topics, and keeps each message as (topic, log time, payload)."""

    HEADER = struct.Struct("<BIQ")

    def __init__(self, url: str, wanted):
        self.url, self.wanted, self.channels, self.subscribed = url, set(wanted), {}, {}
        self.server_info, self.messages, self.error = None, [], None
        self.connected = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()
        if not self.connected.wait(WAIT):
            raise AssertionError(f"the sdk.v1 viewer did not connect to {url}: {self.error}")

    def _run(self) -> None:
        from websockets.exceptions import ConnectionClosed
        from websockets.sync.client import connect

        try:
            with connect(self.url, subprotocols=["foxglove.sdk.v1"], open_timeout=WAIT) as ws:
                self.ws, self.subprotocol = ws, ws.subprotocol
                self.connected.set()
                for frame in ws:
                    if isinstance(frame, str):
                        self._control(json.loads(frame))
                    else:
                        op, sub, log_time = self.HEADER.unpack_from(frame)
                        if op == 1:
                            self.messages.append((self.subscribed[sub], log_time,
                                                  frame[self.HEADER.size:]))
        except ConnectionClosed:
            pass
        except OSError as err:
            self.error = err

    def _control(self, msg: dict) -> None:
        if msg["op"] == "serverInfo":
            self.server_info = msg
        elif msg["op"] == "advertise":
            subscriptions = []
            for channel in msg["channels"]:
                self.channels[channel["topic"]] = channel
                if channel["topic"] in self.wanted:
                    sub = len(self.subscribed) + 1
                    self.subscribed[sub] = channel["topic"]
                    subscriptions.append({"id": sub, "channelId": channel["id"]})
            if subscriptions:
                self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    def received(self, topic: str) -> list:
        return [m for m in list(self.messages) if m[0] == topic]

    def close(self) -> None:
        self.ws.close()
        self.thread.join(10)


class JsViewer:
    """tests/js/ws_v1_client.js under node: @foxglove/ws-protocol's FoxgloveClient."""

    def __init__(self, url: str, wanted, log: Path):
        self.proc = subprocess.Popen(["node", str(JS_DIR / "ws_v1_client.js"), url, *wanted],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=open(log, "w"), text=True, cwd=JS_DIR)
        self.events = []
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.events.append(json.loads(line))

    def of(self, kind: str) -> list:
        return [e for e in list(self.events) if e["event"] == kind]

    def close(self) -> None:
        self.proc.stdin.close()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.thread.join(10)


def js_client_missing() -> str | None:
    if shutil.which("node") is None:
        return "node is not installed (the foxglove.websocket.v1 viewer is Foxglove's npm client)"
    if not (JS_DIR / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
        return ("tests/js/node_modules is missing: scripts/setup.sh installs it where npm is"
                " available (npm ci in tests/js)")
    return None


def config(package: str, name: str) -> str:
    return str(ROOT / package / "config" / f"{name}.yaml")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    require_isolated_network()
    tmp = tmp_path_factory.mktemp("live_view")
    logs = {name: tmp / f"{name}.log" for name in
            ("recorder", "live_view", "trajectory", "controller", "plant", "js", "param")}
    url = f"ws://127.0.0.1:{free_port()}"
    port = url.rsplit(":", 1)[1]
    bag = tmp / "bag"
    js_missing = js_client_missing()
    nodes = [
        NodeProcess("adaptive_control_ros", "bag_recorder", [
            "--ros-args", "-p", f"output:={bag}",
            "-p", "expect_publishers:=/reference,/controller/state,/effort_controller/commands"],
            log=logs["recorder"]),
        NodeProcess("adaptive_control_ros", "live_view", [
            "--ros-args", "-p", f"port:={port}", "-p", "rate:=20.0", "-p", "model:=tr_robot"],
            log=logs["live_view"]),
        NodeProcess("trajectory_ros", "trajectory_node", [
            "--ros-args", "--params-file", config("trajectory_ros", "tr_circle"),
            ], log=logs["trajectory"]),
        NodeProcess("adaptive_control_ros", "controller_node", [
            "--ros-args", "--params-file", config("adaptive_control_ros", "tr_composite")],
            log=logs["controller"]),
    ]
    plant = NodeProcess("plant_sim_ros", "plant_node", [
        "--ros-args", "--params-file", config("plant_sim_ros", "tr_robot"),
        "-p", f"stop_after:={DURATION}", "-p", "wait_for_subscribers:=4"], log=logs["plant"])
    viewers = {}
    try:
        for node in nodes:
            node.__enter__()
        wait_for(lambda: "Foxglove: ws://" in logs["live_view"].read_text(),
                 "live_view serving", logs=[logs["live_view"]], alive=nodes)
        viewers["sdk"] = SdkViewer(url, [topics.CONTROLLER_STATE, SCENE_TOPIC,
                                         topics.PARAMETER_EVENTS])
        if js_missing is None:
            viewers["js"] = JsViewer(url, [topics.CONTROLLER_STATE], logs["js"])
            wait_for(lambda: viewers["js"].of("subscribed"), "the ws-protocol client subscribed",
                     logs=[logs["js"], logs["live_view"]])
        wait_for(lambda: viewers["sdk"].subscribed, "the sdk.v1 viewer subscribed")
        wait_for(lambda: "publishers matched" in logs["recorder"].read_text(),
                 "the recorder matched the loop's publishers", logs=[logs["recorder"]])
        # a parameter change while the viewers watch (the controller takes it at any time);
        # again with a new value until the viewer has one: live_view's reader of
        # /parameter_events matches the controller's writer in its own time (unobservable from
        # here), and a change before that reaches the bag only
        kd_values = []
        while not kd_events(viewers["sdk"]):
            assert len(kd_values) < 30, "no kd change reached the sdk.v1 viewer in 30 tries"
            kd_values.append(150.0 + len(kd_values))
            with NodeProcess("adaptive_control_ros", "param_client",
                             ["set", "/controller", "kd", f"[{kd_values[-1]}, {kd_values[-1]}]"],
                             log=logs["param"]) as pc:
                pc.proc.wait(WAIT)
            assert pc.proc.returncode == 0, logs["param"].read_text()
            deadline = time.monotonic() + 2.0  # pacing of the tries, not an assertion
            while not kd_events(viewers["sdk"]) and time.monotonic() < deadline:
                time.sleep(0.05)
        with plant:
            plant.proc.wait(WAIT)
        assert plant.proc.returncode == 0, logs["plant"].read_text()
        wait_for(lambda: len(viewers["sdk"].received(topics.CONTROLLER_STATE)) >= MESSAGES,
                 f"{MESSAGES} /controller/state messages to the sdk.v1 viewer",
                 logs=[logs["live_view"]])
        if "js" in viewers:
            wait_for(lambda: len(viewers["js"].of("message")) >= MESSAGES,
                     f"{MESSAGES} /controller/state messages to the ws-protocol client",
                     logs=[logs["js"], logs["live_view"]])
    finally:
        for viewer in viewers.values():
            viewer.close()
        codes = [node.stop() for node in reversed(nodes)]
    assert codes == [0] * len(nodes), {p.name: p.read_text()[-2000:] for p in logs.values()
                                       if p.exists()}
    from adaptive_control_ros.recording.bag_reader import read_bag
    return {"viewers": viewers, "bag": read_bag(bag), "js_missing": js_missing,
            "log": logs["live_view"].read_text(), "kd_values": kd_values}


def kd_events(viewer) -> list:
    """The kd values of /controller's parameter events the viewer received."""
    events = [json.loads(data) for _, _, data in viewer.received(topics.PARAMETER_EVENTS)]
    return [p["value"] for e in events if e["node"] == "/controller"
            for p in e["changed"] if p["name"] == "kd"]


def bag_states(bag) -> dict:
    """The bag's /controller/state by stamp: {stamp: {field: list of values}}."""
    states = bag.arrays(topics.CONTROLLER_STATE)
    by_stamp = {}
    for k, t in enumerate(states.t):
        by_stamp[float(t)] = {label: states.fields[label][k].tolist()
                              for label in CONTROLLER_STATE_FIELDS if label != "stamp"}
    return by_stamp


def check_channels(channels: dict) -> None:
    """Every relayed topic and the scene advertised, each with its schema."""
    assert set(channels) == set(RELAYED) | {SCENE_TOPIC}, sorted(channels)
    for topic, relayed in RELAYED.items():
        channel = channels[topic]
        assert channel["encoding"] == "json" and channel["schemaEncoding"] == "jsonschema"
        assert json.loads(channel["schema"]) == relayed.schema
    state = json.loads(channels[topics.CONTROLLER_STATE]["schema"])
    assert list(state["properties"]) == list(CONTROLLER_STATE_FIELDS)
    assert channels[SCENE_TOPIC]["schemaName"] == "foxglove.SceneUpdate"
    assert channels[SCENE_TOPIC]["encoding"] == "protobuf"


def check_against_bag(received: list[tuple[int, dict]], bag) -> None:
    by_stamp = bag_states(bag)
    assert len(received) >= MESSAGES
    for log_time, fields in received:
        assert fields["stamp"] in by_stamp, f"stamp {fields['stamp']} not in the bag"
        assert log_time == round(fields["stamp"] * 1e9)  # the channel's time is sim time
        recorded = by_stamp[fields["stamp"]]
        assert set(fields) == set(CONTROLLER_STATE_FIELDS)
        for label, values in recorded.items():
            assert fields[label] == values, (fields["stamp"], label)
    # a moving loop: the relayed states are of different stamps, at most `rate` per second
    assert len({f["stamp"] for _, f in received}) >= MESSAGES


def test_sdk_v1_viewer_sees_channels_and_the_recorded_controller_states(run):
    viewer = run["viewers"]["sdk"]
    assert viewer.subprotocol == "foxglove.sdk.v1"
    assert viewer.server_info["capabilities"] == []  # read-only: nothing to publish or set
    check_channels(viewer.channels)
    received = [(t, json.loads(data)) for _, t, data in viewer.received(topics.CONTROLLER_STATE)]
    print("sdk.v1:", len(received), "states,", len(viewer.received(SCENE_TOPIC)), "scenes")
    check_against_bag(received, run["bag"])
    scenes = viewer.received(SCENE_TOPIC)
    assert scenes and all(len(data) > 0 for _, _, data in scenes)
    # parameter changes: param_client's kd values as the controller announced them, those
    # from the viewer's (and the recorder's) reader's match on: the last ones sent
    sent = [[v, v] for v in run["kd_values"]]
    seen = kd_events(viewer)
    recorded = [list(e.value) for e in run["bag"].parameter_events() if e.node == "/controller"
                and e.kind == "changed" and e.name == "kd"]
    assert seen and seen == sent[len(sent) - len(seen):], (seen, sent)
    assert len(recorded) >= len(seen) and recorded == sent[len(sent) - len(recorded):], recorded

def test_ws_protocol_client_sees_channels_and_the_recorded_controller_states(run):
    if run["js_missing"]:
        pytest.skip(run["js_missing"])
    viewer = run["viewers"]["js"]
    (info,) = viewer.of("serverInfo")
    assert info["capabilities"] == []
    channels = {c["topic"]: c for e in viewer.of("advertise") for c in e["channels"]}
    check_channels(channels)
    assert not viewer.of("error"), viewer.of("error")
    received = [(int(e["logTime"]), e["data"]) for e in viewer.of("message")]
    print("websocket.v1:", len(received), "states")
    assert {e["topic"] for e in viewer.of("message")} == {topics.CONTROLLER_STATE}
    check_against_bag(received, run["bag"])



@pytest.mark.parametrize("args, reason", [
    (["-p", "topics:=[/joint_states, /cmd_vel]"], "topics: /cmd_vel not relayable; choose from"),
    ("taken", "cannot serve on 127.0.0.1:"),
])
def test_live_view_refuses_a_bad_start_with_the_reason(tmp_path, args, reason):
    require_isolated_network()
    log = tmp_path / "live_view.log"
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        if args == "taken":
            args = ["-p", f"port:={taken.getsockname()[1]}"]
        else:
            args = [*args, "-p", "port:=0"]
        with NodeProcess("adaptive_control_ros", "live_view", ["--ros-args", *args],
                         log=log) as node:
            node.proc.wait(WAIT)
    assert node.proc.returncode == 2, log.read_text()
    assert reason in log.read_text()
