"""Fault tests of issue 8 on the ROS graph (loopback-only namespace): malformed messages on every
subscribed topic while a lockstep loop runs, refused parameters, a controller killed with
SIGKILL (realtime and lockstep), a recorder stopped with SIGINT, every loop node stopped with
SIGINT mid-run. docs/faults.md has the numbers.

The experiment is the one of test_inprocess_equals_ros.py (TR-robot, composite law, payload
circle); its in-process run is the oracle: a lockstep run that malformed messages or a
controller restart must not perturb equals it bit for bit.
"""
from __future__ import annotations

import math
import re
import signal
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from adaptive_control_ros.estimation.observer import JointObserver
from adaptive_control_ros.runner import run_closed_loop
from msgs_schema import qos, rclpy_compat, topics
from msgs_schema.layouts import PLANT_STATUS_LAYOUT, Layout, SchemaError, reference_layout
from msgs_schema.lockstep import time_msg_ns
from msgs_schema.parameter_calls import call_again, set_parameter
from msgs_schema.testing import NodeProcess, rclpy_for_module, spin_until, wait_matched
from test_inprocess_equals_ros import (
    CONTROLLER_CONFIG, PLANT_CONFIG, TRAJECTORY_CONFIG, at_stamps, experiment, rows_by_stamp,
)

CONFIG = CONTROLLER_CONFIG.parent

pytestmark = pytest.mark.ros
NAN, INF = math.nan, math.inf
PERIOD_NS = 1_000_000


ros = pytest.fixture(scope="module")(rclpy_for_module)


# -- graph helpers ---------------------------------------------------------------------------
class Graph:
    """Node processes of one test, each logging to ``<tmp>/<name>.log``; SIGINT to all at exit."""

    def __init__(self, tmp_path: Path):
        self.tmp = tmp_path
        self.procs: dict[str, NodeProcess] = {}

    def start(self, name: str, package: str, executable: str, *args: str) -> NodeProcess:
        proc = NodeProcess(package, executable, ["--ros-args", *args], log=self.tmp / f"{name}.log")
        self.procs[name] = proc.__enter__()
        return proc

    def log(self, name: str) -> str:
        return (self.tmp / f"{name}.log").read_text()

    def logs(self) -> str:
        return "\n".join(f"--- {name}\n{self.log(name)}" for name in self.procs)

    def alive(self) -> dict[str, bool]:
        return {name: p.proc.poll() is None for name, p in self.procs.items()}

    def stop(self, name: str) -> int:
        return self.procs[name].stop()

    def __enter__(self) -> "Graph":
        return self

    def __exit__(self, *exc) -> None:
        for proc in self.procs.values():
            proc.stop()


def plant_args(*extra: str) -> list[str]:
    return ["--params-file", str(PLANT_CONFIG), *extra]


def start_loop(graph: Graph, probe: "Probe", plant_extra=(),
               controller_args=("--params-file", str(CONTROLLER_CONFIG))):
    """trajectory and controller (default: the experiment's parameter files), then, once the
    probe sees their publishers and discovery has settled, the plant: so the probe misses
    nothing from state 0 on (the plant's start gate waits for /joint_states subscribers only)."""
    graph.start("trajectory", "trajectory_ros", "trajectory_node",
                "--params-file", str(TRAJECTORY_CONFIG))
    graph.start("controller", "adaptive_control_ros", "controller_node", *controller_args)
    # the probe's own readers matched (a volatile reader drops what came before it matched)
    wait_matched(probe, 90, subscriptions=[probe.readers[t] for t in (
        topics.REFERENCE, topics.CONTROLLER_STATE, topics.EFFORT_COMMANDS)],
        executor=probe.spinner, what=graph.logs())
    graph.start("plant", "plant_sim_ros", "plant_node", *plant_args(*plant_extra))


def state_ns(msg: JointState) -> int:
    return time_msg_ns(msg.header.stamp)


class Probe(Node):
    """Records the loop's topics, each message with a wall time, and publishes faults.

    The time is when the probe took the message, or with ``source_times`` when its publisher
    sent it (the middleware's source timestamp: the publishers' view, whatever the probe's own
    lag). Each callback also takes what else waits in its subscription's queue, as the bag
    recorder does: a realtime loop sends about 1,000 messages a second, and a probe taking one
    per executor call fell 10 s behind under load.
    """

    def __init__(self, name: str, source_times: bool = False):
        super().__init__(name)
        self.states: list[tuple[float, JointState]] = []
        self.references: list[tuple[float, np.ndarray]] = []
        self.commands: list[tuple[float, np.ndarray]] = []
        self.controller_states: list[np.ndarray] = []
        self.estimates: list[JointState] = []
        self.status: list[dict] = []
        self.received = Counter()
        self.loop_stamp = -1
        """The latest stamp of a whole period (the faults' stamps are not)."""
        self._source_times = source_times
        self.readers = {}
        self.joint_pub = self.create_publisher(JointState, topics.JOINT_STATES, qos.LOOP)
        self.reference_pub = self.create_publisher(Float64MultiArray, topics.REFERENCE, qos.LOOP)
        self.command_pub = self.create_publisher(Float64MultiArray, topics.EFFORT_COMMANDS,
                                                 qos.LOOP)
        self._listen(JointState, topics.JOINT_STATES, self._on_state)
        self._listen(Float64MultiArray, topics.REFERENCE,
                     lambda m, t: self.references.append((t, np.array(m.data))))
        self._listen(Float64MultiArray, topics.EFFORT_COMMANDS,
                     lambda m, t: self.commands.append((t, np.array(m.data))))
        self._listen(Float64MultiArray, topics.CONTROLLER_STATE,
                     lambda m, t: self.controller_states.append(np.array(m.data)))
        self._listen(JointState, topics.OBSERVER_JOINT_STATES,
                     lambda m, t: self.estimates.append(m))
        self._listen(Float64MultiArray, topics.PLANT_STATUS, self._on_status)
        # the EventsExecutor keeps up with a 1 kHz loop (a lagging reader slows the loop down)
        self.spinner = EventsExecutor()
        self.spinner.add_node(self)

    def _on_state(self, msg: JointState, t: float) -> None:
        self.states.append((t, msg))
        stamp = state_ns(msg)
        if stamp % PERIOD_NS == 0:
            self.loop_stamp = max(self.loop_stamp, stamp)

    def _on_status(self, msg: Float64MultiArray, t: float) -> None:
        try:
            self.status.append(PLANT_STATUS_LAYOUT.decode(msg))
        except SchemaError:
            pass  # a fault the probe itself sent to the recorder

    def _listen(self, kind, topic, record):
        source_times = self._source_times

        def counted(msg, info):
            self.received[topic] += 1
            record(msg, info["source_timestamp"] * 1e-9 if source_times else time.time())

        def on_message(msg, info=None):
            if info is None and source_times:  # the EventsExecutor: one (message, info) tuple
                msg, info = msg
            counted(msg, info)
            while (taken := rclpy_compat.take(subscription, raw=False)) is not None:
                counted(*taken)

        subscription = self.create_subscription(kind, topic, on_message, qos.LOOP)
        if source_times:
            rclpy_compat.with_message_info(subscription)
        self.readers[topic] = subscription

    def spin_until(self, condition, timeout: float) -> bool:
        return spin_until(self, condition, timeout, self.spinner)

    def wait(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def status_value(self, field: str) -> float:
        return float(self.status[-1][field][0]) if self.status else math.nan

    def close(self) -> None:
        """Stop spinning and leave the graph: no reader of a finished test stays matched."""
        self.spinner.shutdown()
        self.destroy_node()

    def __enter__(self) -> "Probe":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
        self.destroy_node()


def last_count(text: str, pattern: str) -> int:
    """The number in the last line of a log that matches ``pattern`` (one group), or 0."""
    found = re.findall(pattern, text)
    return int(found[-1]) if found else 0


def oracle_states(steps: int, restart_at: int | None = None):
    """(q, q') at stamps 0..steps of the in-process run (reference at the nodes' stamps);
    ``restart_at``: a fresh law takes over at that step (a controller restarted there)."""
    plant, law, reference = experiment()
    reference = at_stamps(reference, plant.control_period)
    q, dq = [], []
    for start, stop in ((0, restart_at), (restart_at, steps)) if restart_at else ((0, steps),):
        if start > 0:
            law = experiment()[1]
        log = run_closed_loop(plant, law, reference, (stop - start) * plant.control_period)
        q.append(log.q)
        dq.append(log.dq)
    q.append(plant.position[None].copy())
    dq.append(plant.velocity[None].copy())
    return np.vstack(q), np.vstack(dq)


def replica_observer() -> JointObserver:
    """The observer core observer_node builds with its defaults for tr_robot at T = 1 ms."""
    return JointObserver.from_parameters({"model": "tr_robot", "control_period": 1e-3})


# -- malformed messages ----------------------------------------------------------------------
def _joint_state(stamp: int, names, position, velocity, effort) -> JointState:
    msg = JointState(name=list(names), position=list(position), velocity=list(velocity),
                     effort=list(effort))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
    return msg


XP = ("x", "phi")
BAD_STATES = {
    # kind: (names, position, velocity, effort); controller and observer drop every one
    "joint names wrong": (("a", "b"), [0.1, 0.2], [0.0, 0.0], [0.0, 0.0]),
    "a joint missing": (("x",), [0.1], [0.0], [0.0]),
    "no names": ((), [], [], []),
    "position short": (XP, [0.1], [0.0, 0.0], [0.0, 0.0]),
    "position NaN": (XP, [NAN, 0.5], [0.0, 0.0], [0.0, 0.0]),
    "position Inf": (XP, [0.1, INF], [0.0, 0.0], [0.0, 0.0]),
    "effort short": (XP, [0.1, 0.5], [0.0, 0.0], [0.0]),
    "effort NaN and 1e300": (XP, [0.1, 0.5], [0.0, 0.0], [NAN, 1e300]),
    "effort -Inf": (XP, [0.1, 0.5], [0.0, 0.0], [0.0, -INF]),
}
"""A state without effort is well-formed (controller_node's estimator laws then take their own
last effort, trajectory_node reads none): each kind here is malformed for every node."""


def _reference(stamp: float, position=(0.0, 0.5), layout: Layout | None = None,
               data_offset: int = 0, cut: int = 0) -> Float64MultiArray:
    """A reference message: ``layout`` (default: the right one) with the values of a reference
    at ``stamp`` padded to its size, ``cut`` values short."""
    layout = reference_layout(2) if layout is None else layout
    values = [stamp, *position, 0.0, 0.0, 0.0, 0.0]
    values += [0.0] * (layout.size - len(values))
    msg = layout.message()
    msg.data = values[: len(values) - cut]
    msg.layout.data_offset = data_offset
    return msg


def bad_references(stamp: float) -> dict[str, Float64MultiArray]:
    renamed = Layout((("stamp", 1), ("q", 2), ("dq", 2), ("ddq", 2)))
    bigger = Layout((("stamp", 1), ("position", 3), ("velocity", 2), ("acceleration", 2)))
    return {
        "labels wrong": _reference(stamp, layout=renamed),
        "labels missing": _reference(stamp, layout=Layout(())),
        "field size wrong": _reference(stamp, layout=bigger),
        "data short": _reference(stamp, cut=2),
        "data_offset 1": _reference(stamp, data_offset=1),
        "position NaN": _reference(stamp, position=(NAN, 0.5)),
        "position Inf, 1e300": _reference(stamp, position=(1e300, -INF)),
    }


FLOOD = 300
"""Malformed messages per topic (1000 in the fault study of docs/faults.md; 300 prove the
counting as well in a third of the time)."""
FLOOD_RATE = 100.0
"""Per topic and wall second (six topics). A drop costs a node a check and a counter
(msgs_schema.validation.DropCounter logs once per 2 s). Measured: the loop ran at 313 steps/s
before the flood and 344 during it; with a log line per drop (0.5 to 0.8 ms each in rclpy's
logger, even when throttled) it fell from 58-84 to 6-12 (docs/faults.md). At 300 per topic the
two cores saturate (every node also takes and deserialises each message) and the loop waits
behind the queues until the flood ends."""


def recorded_only(k: int, stamp: int) -> dict:
    """Faults on the topics no loop node subscribes to: a controller state of the wrong layout,
    an estimate with a joint missing, a plant status of the wrong size."""
    estimate = _joint_state(stamp, *BAD_STATES["a joint missing"])
    return {
        topics.CONTROLLER_STATE: reference_layout(2).encode(
            {"stamp": stamp * 1e-9, "position": [NAN, k], "velocity": [0, 0],
             "acceleration": [INF, 1e300]}),
        topics.OBSERVER_JOINT_STATES: estimate,
        topics.PLANT_STATUS: Float64MultiArray(data=[float(k)] * (k % 5)),
    }


BAD_COMMANDS = {
    "empty": [],
    "one value": [1.0],
    "three values": [0.0, 0.0, 0.0],
    "NaN": [NAN, 0.0],
    "Inf": [0.0, INF],
    "-Inf and 1e300": [-INF, 1e300],
}


def test_malformed_messages_dropped_counted_loop_unperturbed(ros, tmp_path):
    """FLOOD malformed messages on each subscribed topic of each node while the lockstep loop
    runs (stamps out of order: half a period before the loop's latest): every node lives and
    exits 0 on SIGINT, each drop is counted (plant: /plant/status; controller, trajectory,
    observer: their drop reports), the plant steps on, and the loop's states and the observer's
    estimates equal the in-process run bit for bit. The recorder, which also gets 1000 faults
    on each topic only it subscribes to, stores every message."""
    probe = Probe("fault_probe", source_times=True)  # the plant's send times: the
    # probe spins only when ahead of its flood schedule, so under load it takes nothing during it
    with probe, Graph(tmp_path) as graph:
        graph.start("recorder", "adaptive_control_ros", "bag_recorder",
                    "-p", f"output:={tmp_path / 'bag'}")
        graph.start("observer", "adaptive_control_ros", "observer_node",
                    "-p", "model:=tr_robot", "-p", "control_period:=0.001")
        wait_matched(probe, 90, subscriptions=[probe.readers[topics.OBSERVER_JOINT_STATES]],
                     executor=probe.spinner, what=graph.logs())
        # state 0 once trajectory, controller, observer, recorder and the probe subscribe
        start_loop(graph, probe, plant_extra=("-p", "wait_for_subscribers:=5"))
        assert probe.spin_until(lambda: probe.loop_stamp >= 50 * PERIOD_NS, 90), graph.logs()
        before, t_before = probe.loop_stamp, time.time()
        assert probe.spin_until(lambda: probe.loop_stamp >= before + 300 * PERIOD_NS, 90)
        rate_before = (probe.loop_stamp - before) / PERIOD_NS / (time.time() - t_before)

        sent = Counter()
        state_kinds, command_kinds = list(BAD_STATES), list(BAD_COMMANDS)
        recorded_pubs = {topic: probe.create_publisher(type(msg), topic, qos.LOOP)
                         for topic, msg in recorded_only(0, 0).items()}
        flood_start = time.time()
        for k in range(FLOOD):
            while time.time() < flood_start + k / FLOOD_RATE:  # paced
                probe.spinner.spin_once(timeout_sec=0.001)
            old = probe.loop_stamp - PERIOD_NS // 2  # never a loop stamp, before the latest
            kind = state_kinds[k % len(state_kinds)]
            probe.joint_pub.publish(_joint_state(old, *BAD_STATES[kind]))
            sent["state: " + kind] += 1
            references = bad_references(old * 1e-9)
            kind = list(references)[k % len(references)]
            probe.reference_pub.publish(references[kind])
            sent["reference: " + kind] += 1
            if k % 8 == 0:  # well-formed, 10 ms older than the latest stamp, 1e300 values
                probe.reference_pub.publish(_reference(old * 1e-9 - 0.01, (1e300, 1e300)))
                sent["reference: stale"] += 1
            kind = command_kinds[k % len(command_kinds)]
            probe.command_pub.publish(Float64MultiArray(data=BAD_COMMANDS[kind]))
            sent["command: " + kind] += 1
            # topics only the recorder subscribes to (it stores the bytes, it parses nothing)
            for topic, msg in recorded_only(k, old).items():
                recorded_pubs[topic].publish(msg)
                sent["recorded only: " + topic] += 1
        flood_end = time.time()

        def caught_up(stamp: int):
            """The loop and the observer went 50 steps past ``stamp``: trajectory, controller
            and observer have taken what was sent before it."""
            return lambda: (probe.loop_stamp >= stamp + 50 * PERIOD_NS and probe.estimates
                            and state_ns(probe.estimates[-1]) >= stamp + 50 * PERIOD_NS)

        expected = {
            "plant": FLOOD, "controller states": FLOOD,
            "controller references": sum(n for k, n in sent.items() if k.startswith("reference")),
            "trajectory": FLOOD, "observer": FLOOD,
        }

        def counts():  # the nodes report their counts at most 2 s after the last drop
            return {
                "plant": probe.status_value("dropped_commands"),
                "controller states": last_count(graph.log("controller"),
                                                r"(\d+) joint states dropped"),
                "controller references": last_count(graph.log("controller"),
                                                    r"(\d+) references dropped"),
                "trajectory": last_count(graph.log("trajectory"), r"(\d+) joint states dropped"),
                "observer": last_count(graph.log("observer"), r"(\d+) joint states dropped"),
            }

        assert probe.spin_until(caught_up(probe.loop_stamp), 120), graph.logs()
        assert probe.spin_until(lambda: counts() == expected, 30), (counts(), expected, sent)
        alive = graph.alive()
        # the loop halts first (the plant's status then reports one frozen step count twice),
        # so that the probe has taken every state before the plant goes
        codes = {name: graph.stop(name) for name in ("controller", "trajectory")}
        n_status = len(probe.status)
        halted = lambda: (len(probe.status) >= n_status + 2  # noqa: E731
                          and probe.status[-1]["steps"][0] == probe.status[-2]["steps"][0]
                          == probe.loop_stamp // PERIOD_NS)
        assert probe.spin_until(halted, 60), graph.logs()
        # and the observer's estimate of the last state (a node stopped by SIGINT takes what it
        # has not delivered with it: proof 13 lost the last two)
        assert probe.spin_until(lambda: any(state_ns(m) == probe.loop_stamp
                                            for m in probe.estimates[-20:]), 60), graph.logs()
        codes.update({name: graph.stop(name) for name in ("plant", "observer", "recorder")})
        from adaptive_control_ros.recording.bag_reader import read_bag

        bag = read_bag(tmp_path / "bag")
        # the plant waited for its readers' acknowledgements: the probe takes the rest
        assert probe.spin_until(lambda: all(
            bag.counts[t] == probe.received[t]
            for t in (topics.JOINT_STATES, topics.REFERENCE, topics.EFFORT_COMMANDS)), 30), (
            bag.counts, probe.received)
    assert all(alive.values()) and codes == dict.fromkeys(codes, 0), (alive, codes, graph.logs())

    # the plant stepped all along: new stamps during the flood
    loop = [(t, m) for t, m in probe.states if state_ns(m) % PERIOD_NS == 0]
    arrivals = [t for t, m in loop if flood_start <= t <= flood_end]
    flood_steps = len({state_ns(m) for t, m in loop if flood_start <= t <= flood_end})
    gap = np.diff([flood_start, *arrivals, flood_end]).max()
    # the flood costs the loop little: a drop is a check and a counter (caught_up above: and
    # it went on after the flood)
    rate_during = flood_steps / (flood_end - flood_start)
    assert flood_steps > 0, (rate_during, rate_before, gap)  # the rates: printed below
    # ... and nothing of the loop changed: bit for bit the in-process run
    stamps, q, dq, applied = rows_by_stamp([m for _, m in loop])
    steps = len(stamps) - 1
    np.testing.assert_array_equal(stamps, np.arange(steps + 1) * PERIOD_NS)
    q_ref, dq_ref = oracle_states(steps)
    assert np.array_equal(q, q_ref) and np.array_equal(dq, dq_ref)
    # the observer: one estimate per loop stamp, equal to its core fed the loop's states
    estimates = {state_ns(m): m for m in probe.estimates if state_ns(m) % PERIOD_NS == 0}
    assert sorted(estimates) == list(stamps)
    observer = replica_observer()
    for k, stamp in enumerate(stamps):
        q_hat, dq_hat = observer.update(q[k], applied[k])
        assert list(estimates[stamp].position) == q_hat.tolist(), k
        assert list(estimates[stamp].velocity) == dq_hat.tolist(), k
    # the recorder kept everything, the malformed messages too
    for topic in (topics.JOINT_STATES, topics.REFERENCE, topics.EFFORT_COMMANDS):
        assert bag.counts[topic] == probe.received[topic], (topic, bag.counts, probe.received)
    faults_in_bag = {
        topics.CONTROLLER_STATE: sum(m.layout.dim[1].label == "position"
                                     for _, m in bag.decoded(topics.CONTROLLER_STATE)),
        topics.OBSERVER_JOINT_STATES: sum(list(m.name) == ["x"]
                                          for _, m in bag.decoded(topics.OBSERVER_JOINT_STATES)),
        topics.PLANT_STATUS: sum(len(m.data) != PLANT_STATUS_LAYOUT.size
                                 for _, m in bag.decoded(topics.PLANT_STATUS)),
    }
    assert faults_in_bag == dict.fromkeys(faults_in_bag, FLOOD), faults_in_bag
    print(f"flood: {dict(sent)}; counted {expected}; {flood_end - flood_start:.1f} s, "
          f"{flood_steps} loop steps during it (longest wait {gap:.3f} s), {steps} in all; "
          f"{rate_before:.0f} steps/s before the flood, "
          f"{flood_steps / (flood_end - flood_start):.0f} during it")


# -- parameters ------------------------------------------------------------------------------
def _param(name: str, value) -> Parameter:
    return Parameter(name, value=value)


REFUSALS = {
    # node: (an accepted change, then [(refused parameter, words of the reason)])
    "plant": (_param("command_timeout", 0.5), [
        (_param("command_timeout", "fast"), "Wrong parameter type"),
        (_param("command_timeout", -1.0), "out of range"),
        (_param("command_timeout", NAN), "command_timeout"),
        (_param("joint_damping", [1.0]), "joint_damping: 1 values given, 2 expected"),
        (_param("effort_limit", [1.0, -5.0]), "effort_limit: -5.0 is below the minimum"),
        (_param("timeout_action", "explode"), "'explode' is not one of zero, hold"),
        (_param("mode", "realtime"), "read-only"),
    ]),
    "trajectory": (_param("time_scale", 0.5), [
        (_param("radius", "big"), "Wrong parameter type"),
        (_param("center", [0.0, 0.0, 0.0]), "center: 3 values given, 2 expected"),
        (_param("radius", -0.1), "radius must be finite and >= 0"),
        (_param("radius", 0.5), "out of the pendulum's reach"),
        (_param("time_scale", -1.0), "time_scale must be finite and >= 0"),
        (_param("omega", INF), "omega"),
        (_param("trajectory", "xy_circle"), "read-only"),
    ]),
    "controller": (_param("kd", [150.0, 100.0]), [
        (_param("kd", "stiff"), "Wrong parameter type"),
        (_param("kd", [1.0, 2.0, 3.0]), "kd: 3 values given, 2"),
        (_param("kd", [-5.0, 100.0]), "kd: -5.0 is below the minimum 0.0"),
        (_param("kd", [1e6, 1e6]), "beyond the sampled-data stability limit"),
        (_param("p0", [1.0, 1.0]), "p0: 2 values given, 3"),
        (_param("lambda0", 2000.0), "lambda0: lambda0 T = 2 > 1"),
        (_param("k1", NAN), "k1"),
        (_param("controller", "direct"), "read-only"),
    ]),
    "observer": (_param("filter_pole_real", [-50.0, -50.0]), [
        (_param("use_measured_velocity", "yes"), "Wrong parameter type"),
        (_param("inertia", [1.0]), "inertia: 1 values given, 2 expected"),
        (_param("filter_pole_real", [1.0, -37.0]), "must be < 0"),
        (_param("filter_pole_imag", [5000.0, 37.0]), "must lie in [0, pi/T"),
        (_param("measurement_variance", [0.0, 1e-7]), "must be > 0"),
        (_param("gain_method", "magic"), "'magic' is not one of poles, riccati"),
        (_param("model", "arm3"), "read-only"),
    ]),
}


def test_bad_parameters_refused_with_reason_old_value_kept(ros, tmp_path):
    """On each node, set_parameters with a wrong type, length or range (and a read-only one)
    is refused with its reason and get_parameters still gives the value before; a good value
    set first shows that the values read back are the node's own."""
    from rclpy.parameter import parameter_value_to_python

    probe = Probe("parameter_probe")
    with probe, Graph(tmp_path) as graph:
        graph.start("plant", "plant_sim_ros", "plant_node", *plant_args())
        graph.start("trajectory", "trajectory_ros", "trajectory_node",
                    "--params-file", str(TRAJECTORY_CONFIG))
        graph.start("controller", "adaptive_control_ros", "controller_node",
                    "--params-file", str(CONTROLLER_CONFIG))
        graph.start("observer", "adaptive_control_ros", "observer_node", "-p", "model:=tr_robot")

        # each set and get sent again if its answer is lost (parameter_calls), on the probe's
        # executor
        def set_(client, param):
            return set_parameter(probe.spinner, client, param.name,
                                 param.to_parameter_msg().value, 30)

        def values(client, names):
            return [parameter_value_to_python(v) for v in call_again(
                probe.spinner, lambda: client.get_parameters(names), 30, "get_parameters").values]

        refused = {}
        for node, (accepted, bad) in REFUSALS.items():
            client = AsyncParameterClient(probe, node)
            assert client.wait_for_services(timeout_sec=60), graph.logs()
            successful, reason = set_(client, accepted)
            assert successful, (node, reason)
            names = sorted({p.name for p, _ in bad} | {accepted.name})
            before = values(client, names)
            assert before[names.index(accepted.name)] == pytest.approx(accepted.value)
            for param, reason in bad:
                successful, why = set_(client, param)
                refused[(node, param.name, repr(param.value))] = why
                assert not successful and reason in why, (node, param, why)
            assert values(client, names) == before, (node, names)
        alive = graph.alive()
    assert all(alive.values()), graph.logs()
    for key, reason in refused.items():
        print(key, "->", reason)


# -- a controller killed ---------------------------------------------------------------------
def tracking_error(probe: Probe, seconds: float, after: float = 0.0) -> float:
    """Largest |q - q_d| over the states the plant sent in its last ``seconds`` (source times)
    up to the newest the probe has taken, and not before ``after``; q_d from the /reference of
    the same stamp; inf when none pairs. Judged on what the probe has taken: a probe that lags
    behind the 1 kHz of messages (a loaded machine) is judged late, never on an empty window
    (inf for as long as it lagged more than ``seconds``, as it was when it reckoned the window
    back from its own wall clock)."""
    if not probe.states:
        return math.inf
    since = max(probe.states[-1][0] - seconds, after)
    references = {round(r[0] * 1e9): r[1:3] for _, r in probe.references[-4000:]}
    errors = [np.abs(np.asarray(m.position) - references[state_ns(m)]).max()
              for t, m in probe.states[-2000:] if t >= since and state_ns(m) in references]
    return float(max(errors)) if errors else math.inf


def test_realtime_controller_killed_watchdog_safe_effort_restart_resumes(ros, tmp_path):
    """Realtime plant (command_timeout 0.5 s, timeout_action zero): after SIGKILL of the
    controller the plant applies zero effort once the last command is older than the timeout
    and holds it; a new controller takes over (commands non-zero again) and tracks the circle
    again. Asserted on what the plant publishes (its states' effort field, its /plant/status)
    and on its own source timestamps; the timeout is large against a shared VM's stalls.

    T = 5 ms and the computed-torque law (tr_computed_torque.yaml), latest_state_only (a
    controller behind the plant answers the newest state, never a backlog): on this shared
    machine a Python controller falls behind a 1 or 2 ms realtime plant; and the composite law
    of tr_composite.yaml, tuned at 1 ms, diverged at 5 ms after the large error a late start or
    a restart leaves (docs/faults.md). The plant has viscous damping (b = 5 N s/m on x, 2 N m s
    on phi, unknown to the law): without it the robot coasts under zero effort for as long as
    the new controller takes to start (19 s under two CPU hogs), x and phi drift metres and
    radians away, and the law's first efforts (4e6 N) are refused as malformed; with it the
    robot comes to rest within seconds wherever the outage ends, and the law's error from the
    unmodelled b (about b |q'| / (KD lam) = 2e-3 m) stays inside the tracking check."""
    timeout, period = 0.5, 0.005
    controller_args = ("--params-file", str(CONFIG / "tr_computed_torque.yaml"),
                       "-p", f"control_period:={period}", "-p", "latest_state_only:=true")
    probe = Probe("realtime_probe", source_times=True)
    nonzero = lambda m: bool(np.any(np.asarray(m.effort) != 0))  # noqa: E731
    with probe, Graph(tmp_path) as graph:
        start_loop(graph, probe, plant_extra=("-p", "mode:=realtime",
                                              "-p", f"control_period:={period}",
                                              "-p", f"command_timeout:={timeout}",
                                              "-p", "joint_damping:=[5.0, 2.0]"),
                   controller_args=controller_args)
        controlled = lambda since: any(t > since and nonzero(m)  # noqa: E731
                                       for t, m in probe.states[-50:])
        assert probe.spin_until(lambda: controlled(0.0), 90), graph.logs()
        assert probe.spin_until(lambda: tracking_error(probe, 0.5) < 0.01, 90), graph.logs()
        error_before = tracking_error(probe, 0.5)
        # outages counted so far (at start-up, when the plant came before the controller's
        # first command, and any stall longer than the timeout): the kill adds one
        assert probe.spin_until(lambda: bool(probe.status), 60), "no /plant/status"
        counted = probe.status_value("watchdog_timeouts")
        controller = graph.procs["controller"].proc
        controller.send_signal(signal.SIGKILL)
        assert controller.wait(10) == -signal.SIGKILL
        t_kill = time.time()
        # the plant reports the outage in a status of a sim time after the kill (a lagging
        # probe may still take older ones: one of sim time 0.91 s, before the controller had
        # released the start-up watchdog, came after the kill under two CPU hogs), and 20
        # zero states
        killed_sim = state_ns(probe.states[-1][1]) * 1e-9
        assert probe.spin_until(lambda: probe.status_value("stamp") > killed_sim
                                and probe.status_value("watchdog_active") == 1.0
                                and sum(not nonzero(m) for t, m in probe.states[-200:]
                                        if t > t_kill) >= 20, 60), graph.logs()
        status = probe.status[-1]
        # restart: a fresh controller (fresh estimate) in the running loop
        graph.start("controller2", "adaptive_control_ros", "controller_node", *controller_args)
        t_restart = time.time()
        assert probe.spin_until(lambda: controlled(t_restart), 90), (
            f"since the restart the probe took {sum(t > t_restart for t, _ in probe.states)} "
            f"states, {sum(t > t_restart for t, _ in probe.references)} references\n"
            + graph.logs())
        t_back = min(t for t, m in probe.states if t > t_restart and nonzero(m))
        tracking = probe.spin_until(lambda: tracking_error(probe, 0.5, t_back) < 0.01, 90)
        error_after, t_tracking = tracking_error(probe, 0.5, t_back), time.time()
        logs = graph.logs()
        alive = graph.alive()
    assert alive == {"trajectory": True, "controller": False, "plant": True,
                     "controller2": True}, logs
    # times are the publishers' own source stamps: the probe's lag does not enter
    states = [(t, m) for t, m in probe.states if t < t_back]
    # the outage: the zero states up to the new controller's first command; before them the
    # plant held the last command it took (the last sent, or one before it when the kill cut
    # the last one's delivery to the plant), from the first state that carried it
    k_zero = len(states)
    while not nonzero(states[k_zero - 1][1]):
        k_zero -= 1
    last = np.asarray(states[k_zero - 1][1].effort)
    k_held = k_zero - 1
    while np.array_equal(states[k_held - 1][1].effort, last):
        k_held -= 1
    sent = [(t, c) for t, c in probe.commands if t < t_kill]
    t_command = max(t for t, c in sent if np.array_equal(c, last))
    held = [m for _, m in states[k_zero:]]
    t_zero = states[k_zero][0]
    print(f"realtime: the plant held the command sent at the kill for {k_zero - k_held} "
          f"states, zero effort {t_zero - t_command:.3f} s after it was sent; "
          f"{len(held)} states held at zero; commands back {t_back - t_kill:.1f} s after the "
          f"kill, tracking {t_tracking - t_back:.1f} s after that; |q - q_d| "
          f"{error_before:.2e} before, {error_after:.2e} after; status {status}")
    # the held command is one of the last the controller sent before the kill; zero from the
    # timeout on until the new controller, never earlier (the plant took the command after it
    # was sent and waited the timeout from then on)
    assert t_command >= sent[-10][0], (t_command, [t for t, _ in sent[-10:]])
    assert all(not nonzero(m) for m in held) and len(held) >= 20
    assert t_zero >= t_command + timeout
    # the kill's outage, one more than counted before it
    assert status["watchdog_timeouts"][0] >= counted + 1 and status["watchdog_active"][0] == 1.0, \
        (counted, status)
    assert tracking, (f"|q - q_d| {error_after:.3g} after the restart; the probe took "
                      f"{sum(t > t_back for t, _ in probe.states)} states and "
                      f"{sum(t > t_back for t, _ in probe.references)} references sent after "
                      f"the first new command\n{logs}")


def test_lockstep_controller_killed_time_freezes_restart_resumes(ros, tmp_path):
    """Lockstep: after SIGKILL of the controller no new stamp comes (sim time frozen, the plant
    re-announces its state); a new controller continues from that very stamp and the run
    completes (stop_after), bit for bit the in-process run whose law restarts at that step."""
    probe = Probe("lockstep_kill_probe")
    steps = 800
    with probe, Graph(tmp_path) as graph:
        start_loop(graph, probe, plant_extra=("-p", "wait_for_subscribers:=3", "-p",
                                       f"stop_after:={steps * 1e-3}"))
        assert probe.spin_until(lambda: probe.loop_stamp >= 300 * PERIOD_NS, 90), graph.logs()
        controller = graph.procs["controller"].proc
        n_kill = len(probe.states)
        controller.send_signal(signal.SIGKILL)
        assert controller.wait(10) == -signal.SIGKILL

        def reannounced():  # index of the first state that repeats a stamp after the kill
            seen = {state_ns(m) for _, m in probe.states[:n_kill]}
            for k in range(n_kill, len(probe.states)):
                if state_ns(probe.states[k][1]) in seen:
                    return k
                seen.add(state_ns(probe.states[k][1]))
            return None

        # the plant re-announces the frozen state (resend_period) and reports the outage
        assert probe.spin_until(lambda: reannounced() is not None, 60), graph.logs()
        k_again = reannounced()
        frozen = state_ns(probe.states[k_again][1])
        assert probe.spin_until(lambda: probe.status_value("watchdog_active") == 1.0
                                and probe.status_value("steps") == frozen // PERIOD_NS, 60)
        status = probe.status[-1]
        n_restart = len(probe.states)
        frozen_states = {state_ns(m) for _, m in probe.states[k_again:n_restart]}
        graph.start("controller2", "adaptive_control_ros", "controller_node",
                    "--params-file", str(CONTROLLER_CONFIG))
        plant = graph.procs["plant"].proc
        assert probe.spin_until(lambda: plant.poll() is not None
                                and probe.loop_stamp == steps * PERIOD_NS, 120), graph.logs()
        code = plant.returncode
    print(f"lockstep: frozen at {frozen * 1e-9:.3f} s, re-announced {sorted(frozen_states)}, "
          f"status {status}")
    assert code == 0, graph.logs()
    assert frozen_states == {frozen}  # nothing but the frozen state, re-announced
    assert status["watchdog_active"][0] == 1.0 and status["steps"][0] == frozen // PERIOD_NS
    stamps, q, dq, _ = rows_by_stamp([m for _, m in probe.states])
    np.testing.assert_array_equal(stamps, np.arange(steps + 1) * PERIOD_NS)
    q_ref, dq_ref = oracle_states(steps, restart_at=frozen // PERIOD_NS)
    assert np.array_equal(q, q_ref) and np.array_equal(dq, dq_ref)


# -- a recorder stopped ----------------------------------------------------------------------
def test_recorder_sigint_bag_holds_every_message_up_to_the_stop(ros, tmp_path):
    """SIGINT to the recorder while the lockstep loop runs: it exits 0, the bag opens with the
    rosbags Reader, and per loop topic it holds exactly the stream the probe received, from the
    first message to one at or after the stop, nothing missing."""
    from rosbags.rosbag2 import Reader

    from adaptive_control_ros.recording.bag_reader import read_bag

    bag_dir = tmp_path / "bag"
    probe = Probe("recorder_probe")
    with probe, Graph(tmp_path) as graph:
        graph.start("recorder", "adaptive_control_ros", "bag_recorder", "-p", f"output:={bag_dir}")
        start_loop(graph, probe,
                   plant_extra=("-p", "wait_for_subscribers:=4", "-p", "stop_after:=1.5"))
        assert probe.spin_until(lambda: probe.loop_stamp >= 500 * PERIOD_NS, 90), graph.logs()
        at_stop = {topic: probe.received[topic] for topic in
                   (topics.JOINT_STATES, topics.REFERENCE, topics.EFFORT_COMMANDS)}
        code = graph.stop("recorder")
        stopped_at = probe.loop_stamp
        plant = graph.procs["plant"].proc
        assert probe.spin_until(lambda: plant.poll() is not None
                                and probe.loop_stamp == 1500 * PERIOD_NS, 120), graph.logs()
    assert code == 0, graph.log("recorder")
    with Reader(bag_dir) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert reader.message_count == sum(counts.values())
    bag = read_bag(bag_dir)
    recorded = {
        topics.JOINT_STATES: [(state_ns(m), list(m.position)) for _, m in probe.states],
        topics.REFERENCE: [r.tolist() for _, r in probe.references],
        topics.EFFORT_COMMANDS: [c.tolist() for _, c in probe.commands],
    }
    in_bag = {
        topics.JOINT_STATES: [(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                               m.position.tolist()) for _, m in bag.decoded(topics.JOINT_STATES)],
        topics.REFERENCE: [m.data.tolist() for _, m in bag.decoded(topics.REFERENCE)],
        topics.EFFORT_COMMANDS: [m.data.tolist() for _, m in bag.decoded(topics.EFFORT_COMMANDS)],
    }
    for topic, seen in recorded.items():
        n = len(in_bag[topic])
        assert counts[topic] == n >= at_stop[topic], (topic, n, at_stop[topic])
        assert in_bag[topic] == seen[:n], topic
    last = in_bag[topics.JOINT_STATES][-1][0]
    print(f"recorder: SIGINT at stamp {stopped_at * 1e-9:.3f} s, bag up to {last * 1e-9:.3f} s, "
          f"{ {t: len(v) for t, v in in_bag.items()} } messages, of "
          f"{ {t: len(v) for t, v in recorded.items()} } in the run")
    assert last >= stopped_at


# -- nodes stopped mid-run -------------------------------------------------------------------
def test_sigint_mid_run_every_node_exits_0_without_an_error(ros, tmp_path):
    """SIGINT to each loop node while the lockstep loop runs (plant, then controller, then
    trajectory): each exits 0 and logs no error. rclpy's own signal handler shut the context down
    inside a callback, whose publish then failed and was logged FATAL with its traceback (1 run
    of 5 of this test before runtime._stop_on_signals; msgs_schema/test/test_runtime.py catches
    it every time)."""
    probe = Probe("sigint_probe")
    with probe, Graph(tmp_path) as graph:
        start_loop(graph, probe, plant_extra=("-p", "wait_for_subscribers:=3"))
        assert probe.spin_until(lambda: probe.loop_stamp >= 300 * PERIOD_NS, 90), graph.logs()
        codes = {name: graph.stop(name) for name in ("plant", "controller", "trajectory")}
    assert codes == {"controller": 0, "trajectory": 0, "plant": 0}, graph.logs()
    for name in codes:
        for error in ("FATAL", "ERROR", "Traceback", "Error occurred"):
            assert error not in graph.log(name), graph.log(name)


# -- huge values -----------------------------------------------------------------------------
def test_huge_command_dropped_and_divergence_reported(ros, tmp_path):
    """Commands of 1e300 (beyond MAX_ABS_VALUE) are dropped and counted: the lockstep plant
    waits on. 1e6 N is accepted (the TR-robot has no ctrlrange: effort_limit 1e9) and makes
    MuJoCo diverge within a few steps, which alone would reset the state to qpos0 and t = 0.
    The plant restores the state before that step, steps with zero effort instead, counts the
    divergence in /plant/status and logs it; its stamps go on by exactly one period."""
    probe = Probe("huge_command_probe")
    answered: set[int] = set()

    def answer(msg):
        stamp = state_ns(msg)
        if stamp % PERIOD_NS or stamp in answered or len(answered) >= 40:
            return
        answered.add(stamp)
        if len(answered) <= 3:
            probe.command_pub.publish(Float64MultiArray(data=[1e300, -1e300]))
        probe.command_pub.publish(Float64MultiArray(data=[1e6, 1e6]))

    probe.create_subscription(JointState, topics.JOINT_STATES, answer, qos.LOOP)
    with probe, Graph(tmp_path) as graph:
        graph.start("plant", "plant_sim_ros", "plant_node",
                    *plant_args("-p", "wait_for_subscribers:=2"))
        assert probe.spin_until(lambda: probe.loop_stamp == 40 * PERIOD_NS
                                and probe.status_value("divergences") >= 1
                                and probe.status_value("dropped_commands") == 3, 60), graph.logs()
        alive = graph.alive()
        log = graph.log("plant")
    assert all(alive.values())
    stamps, q, dq, applied = rows_by_stamp([m for _, m in probe.states])
    np.testing.assert_array_equal(stamps, np.arange(41) * PERIOD_NS)  # no reset to t = 0
    assert np.all(np.abs(dq) < 1e10) and np.all(np.isfinite(q))
    diverged = np.flatnonzero(np.all(applied == 0.0, axis=1)[1:]) + 1  # zero effort instead
    assert len(diverged) == probe.status_value("divergences") >= 1
    assert np.all(applied[1:diverged[0]] == 1e6)
    assert "MuJoCo diverged (mjWARN_BAD" in log and "stepping with zero effort instead" in log
    assert "3 commands dropped" in log or "1 commands dropped" in log
    print(f"1e6 N: divergences at steps {diverged.tolist()}, |q'| up to {np.abs(dq).max():.3g}")


def test_huge_joint_state_dropped_and_counted(ros, tmp_path):
    """The probe plays plant and trajectory for controller and observer: states 0, 1, 2 with
    their references, state 1 once more first with q = 1e300 (a stamp not yet answered).
    Wanted: the 1e300 state dropped and counted by both, every command and estimate the one
    of the undisturbed run."""
    plant, law, reference = experiment()
    observer = replica_observer()
    probe = Probe("huge_state_probe")
    with probe, Graph(tmp_path) as graph:
        graph.start("controller", "adaptive_control_ros", "controller_node",
                    "--params-file", str(CONTROLLER_CONFIG))
        graph.start("observer", "adaptive_control_ros", "observer_node", "-p", "model:=tr_robot")
        assert probe.spin_until(lambda: probe.joint_pub.get_subscription_count() >= 3
                                and probe.reference_pub.get_subscription_count() >= 2, 60)
        wait_matched(probe, 60, subscriptions=[probe.readers[topics.OBSERVER_JOINT_STATES],
                                               probe.readers[topics.CONTROLLER_STATE],
                                               probe.readers[topics.EFFORT_COMMANDS]],
                     executor=probe.spinner)
        estimated = lambda k: any(state_ns(m) == k * PERIOD_NS for m in probe.estimates)  # noqa: E731
        expected_commands, expected_estimates = [], []
        for k in range(3):
            t = k * PERIOD_NS
            q_d, dq_d, ddq_d = reference(t * 1e-9)
            reference_msg = reference_layout(2).encode(
                {"stamp": t * 1e-9, "position": q_d, "velocity": dq_d, "acceleration": ddq_d})
            q, dq, u = plant.position.copy(), plant.velocity.copy(), plant.applied_effort.copy()
            if k == 1:  # state 0 answered by both: their readers have matched the probe
                probe.joint_pub.publish(_joint_state(t, XP, [1e300, q[1]], dq, u))
            command = law.compute(q, dq, q_d, dq_d, ddq_d, u).copy()
            expected_commands.append(command)
            expected_estimates.append(observer.update(q, u)[0].copy())
            # as a lockstep plant and the trajectory do: the state and its reference again
            # until both have answered it (what a reader takes before it has matched the
            # probe's writer is lost, and the writer's count of matched readers does not say
            # the readers have matched it); a repeated stamp is answered once by the
            # controller, its estimate repeated by the observer
            for _ in range(120):
                probe.reference_pub.publish(reference_msg)
                probe.joint_pub.publish(_joint_state(t, XP, q, dq, u))
                if probe.spin_until(lambda: len(probe.controller_states) >= k + 1
                                    and estimated(k), 1.0):
                    break
            assert len(probe.controller_states) == k + 1 and estimated(k), graph.logs()
            plant.step(command)
        assert probe.spin_until(lambda: len(probe.commands) >= 3, 30)
        # the drop reports come at most DROP_REPORT_S (2 s) after the drop
        assert probe.spin_until(lambda: all("1 joint states dropped" in graph.log(node)
                                            for node in ("controller", "observer")), 30), graph.logs()
        graph_logs = {node: graph.log(node) for node in ("controller", "observer")}
    commands = [c for _, c in probe.commands]
    estimates = [np.array(m.position) for m in {state_ns(m): m for m in probe.estimates}.values()]
    assert len(commands) == 3 and np.allclose(commands, expected_commands, rtol=1e-12), commands
    assert np.allclose(estimates, expected_estimates, rtol=1e-12), estimates
    for node in ("controller", "observer"):
        assert "1 joint states dropped (1 since the last report): 1 x position holds 1e+300, " \
               "beyond +-1e+06" in graph_logs[node], graph_logs[node]


def test_malformed_states_with_later_stamps_do_not_stop_the_loop(ros, tmp_path):
    """64 joint states with a NaN position and stamps 100 s ahead, and 64 well-formed
    references of those stamps (more than the controller's buffer of 16; before the fix 16 such
    states stopped the loop: the trajectory answered them and the controller evicted the
    earliest reference): trajectory, controller and observer drop the states, the controller
    evicts the stray references, the loop goes on (another 200 steps)."""
    probe = Probe("later_stamps_probe")
    with probe, Graph(tmp_path) as graph:
        start_loop(graph, probe, plant_extra=("-p", "wait_for_subscribers:=3"))
        assert probe.spin_until(lambda: probe.loop_stamp >= 100 * PERIOD_NS, 90), graph.logs()
        ahead = 100 * 10**9
        for k in range(64):
            probe.joint_pub.publish(_joint_state(ahead + k * PERIOD_NS,
                                                 *BAD_STATES["position NaN"]))
            # and well-formed references of those stamps: the controller keeps the 16 nearest
            # its latest state, so the one the loop waits for stays
            probe.reference_pub.publish(_reference((ahead + k * PERIOD_NS) * 1e-9))

        def loop():
            return max(state_ns(m) for _, m in probe.states if state_ns(m) < ahead)

        # the controller has taken the 64 (its drop report), then the loop goes on
        assert probe.spin_until(lambda: last_count(graph.log("controller"),
                                                   r"(\d+) joint states dropped") == 64, 60), \
            graph.log("controller")
        reached = loop()
        going_on = probe.spin_until(lambda: loop() >= reached + 200 * PERIOD_NS, 60)
        print(f"64 states 100 s ahead: the loop stood at {reached * 1e-9:.3f} s, then "
              f"{loop() * 1e-9:.3f} s")
    assert going_on, graph.logs()
