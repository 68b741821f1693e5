"""Lockstep cycles per wall second of the full graph: bag_recorder (every project topic),
trajectory_node, controller_node, plant_node and, with ``--observer``, observer_node between the
plant and the controller; started as scripts/experiments/lib.sh starts a case, with the
package config files of the TR-robot (or ``--robot``: any case of benchlib.ROBOT_CASES, whose
missing configs ``benchlib.case_files`` writes) and the ``--law``.

The rate comes from the bag: the recorder stamps each /joint_states with its arrival time
(the middleware's receive time), so cycles per second = new stamps / wall time between the first
and the last, with no extra subscriber on the graph. Each node's CPU share over the same window
comes from /proc (user + system time). ``--profile S`` also samples every node with py-spy for
S wall seconds mid-run (a separate run; py-spy slows what it samples) and reports the functions
where each process spends its time. Variants, to see what moves the rate: ``--no-recorder``
(a /joint_states probe in this process takes the arrival stamps instead) and
``--trajectory-sim-time`` (trajectory_node with use_sim_time true: a /clock take per cycle);
``--composed`` (the loop nodes in one container process, the recorder in its own);
``--no-publish-ahead`` (trajectory_node answers each state only when it arrives: the trajectory
back on the loop's critical path); ``--live-view`` (live_view beside the graph, a Foxglove viewer
subscribed to all its channels); ``--loop-env`` and ``--recorder-env`` (environment variables of
the loop nodes' or the recorder's processes only, e.g. Fast DDS settings).

Run inside scripts/ns.sh (scripts/bench.sh does).
"""
from __future__ import annotations

import argparse
import collections
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Optional

import numpy as np

from benchlib import ROBOT_CASES, Graph, case_files, emit, log, require_namespace, stats_us


def run_graph(robot: str, law: str, duration: float, observer: bool, workdir: Path,
              profile_s: float = 0.0, recorder: bool = True, trajectory_sim_time: bool = False,
              publish_ahead: bool = True, live_view: bool = False,
              composed: bool = False, loop_env: Optional[dict] = None,
              recorder_env: Optional[dict] = None, intra_process: bool = False) -> dict:
    files = case_files(robot, law, workdir / "params")
    bag = workdir / "bag"
    shutil.rmtree(bag, ignore_errors=True)  # this benchmark's own bag of an earlier run
    graph = Graph(workdir / "logs")
    probe = None if recorder else Probe()
    with graph:
        if recorder:
            graph.start("bag_recorder", "adaptive_control_ros", "bag_recorder",
                        ["-p", f"output:={bag}"], env=recorder_env)
        viewer = _start_live_view(graph, robot) if live_view else None
        time.sleep(1.0)
        controller_args = ["--params-file", str(files["controller"])]
        nodes = []  # (label, package, executable, arguments after --ros-args)
        if observer:
            nodes.append(("observer", "adaptive_control_ros", "observer_node",
                          ["-p", f"model:={robot}", "-p", "control_period:=0.001",
                           "-p", "use_measured_velocity:=true"]))
            controller_args += ["-r", "/joint_states:=/observer/joint_states"]
        nodes.append(("trajectory", "trajectory_ros", "trajectory_node",
                      ["--params-file", str(files["trajectory"]),
                       "-p", f"use_sim_time:={str(trajectory_sim_time).lower()}",
                       "-p", f"publish_ahead:={str(publish_ahead).lower()}"]))
        nodes.append(("controller", "adaptive_control_ros", "controller_node", controller_args))
        nodes.append(("plant", "plant_sim_ros", "plant_node",
                      ["--params-file", str(files["plant"]),
                       "-p", f"stop_after:={duration}", "-p", "wait_for_subscribers:=3"]))
        if composed:  # one container process (it ends with the plant)
            segments = ["--use-intra-process-comms"] if intra_process else []
            for _, package, exe, args in nodes:
                segments += [f"{package}/{exe}", "--ros-args", *args, "--"]
            graph.start("loop", "adaptive_control_ros", "container", segments[:-1],
                        ros_args=False, env=loop_env)
        else:
            for label, package, exe, args in nodes[:-1]:
                graph.start(label, package, exe, args, env=loop_env)
            graph.start(*nodes[-1], env=loop_env)
        profiler = None
        if profile_s > 0:
            profiler = _start_profilers(graph, workdir, profile_s)
        rc = graph.wait("loop" if composed else "plant", timeout=120.0 + 20 * duration,
                        idle=time.sleep if probe is None else probe.spin)
        if probe is None:
            time.sleep(0.5)
        else:
            probe.spin(0.5)
            probe.close()
        if viewer is not None:
            viewer.close()
        codes = graph.stop()
    if rc != 0:
        raise RuntimeError(f"plant exited with {rc}; logs in {graph.logdir}")
    if probe is None:
        from adaptive_control_ros.recording.bag_reader import read_bag
        bag_data = read_bag(bag)
        js = bag_data.joint_states()
        stamps, arrivals, counts = js.t, js.log_time, dict(bag_data.counts)
    else:
        stamps, arrivals, counts = np.array(probe.stamps), np.array(probe.arrivals), {}
    result = _rates(stamps, arrivals, graph)
    result["messages"] = counts
    result["exit_codes"] = codes
    if viewer is not None:
        result["live_view_messages"] = viewer.counts
    if profiler is not None:
        result["profile"] = _profile_summary(profiler)
    return result


class Probe:
    """Without a recorder: a subscriber of /joint_states in this process keeps the stamp and
    the middleware's arrival time of each state, on the EventsExecutor as the recorder (its
    message info through ``benchlib.with_message_info``)."""

    def __init__(self):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from sensor_msgs.msg import JointState
        from msgs_schema import qos, topics
        from msgs_schema.layouts import stamp_seconds
        from benchlib import with_message_info
        self.stamps, self.arrivals = [], []
        rclpy.init()
        self.node = rclpy.create_node("bench_lockstep_probe")

        def on_state(msg, info) -> None:
            self.stamps.append(stamp_seconds(msg.header.stamp))
            self.arrivals.append(info["received_timestamp"])

        with_message_info(self.node.create_subscription(
            JointState, topics.JOINT_STATES, on_state, qos.LOOP))
        self.executor = EventsExecutor()
        self.executor.add_node(self.node)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        import rclpy
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown()


def _rates(stamps: np.ndarray, log_time: np.ndarray, graph: Graph) -> dict:
    stamps_ns = np.rint(stamps * 1e9).astype(np.int64)
    first = np.r_[True, np.diff(stamps_ns) != 0]  # drop re-announcements of a stamp
    arrival = log_time[first] * 1e-9
    cycles = int(first.sum()) - 1
    wall = float(arrival[-1] - arrival[0])
    periods = np.diff(arrival)
    # CPU window: the run's steady part, the middle of the interval between the first and the
    # last state's arrival, in monotonic time (the arrival stamps are wall clock). The plant's
    # process start and exit bounded it until 2026-12-24: with 2 s runs the window then held
    # part of the start gate's idle second (composed: 84 us of CPU per cycle where the
    # container's main thread was 98 % busy)
    wall_to_monotonic = time.monotonic() - time.time()
    first_s, last_s = arrival[0] + wall_to_monotonic, arrival[-1] + wall_to_monotonic
    share = graph.cpu_share(first_s + 0.2 * wall, last_s - 0.1 * wall)
    rate = cycles / wall
    return {
        "cycles": cycles, "wall_s": wall, "cycles_per_s": rate,
        "real_time_factor": rate * 1e-3,
        "cycle": stats_us(periods),
        "cpu_share": share,
        "cpu_us_per_cycle": {k: v / rate * 1e6 for k, v in share.items()},
    }


def _start_live_view(graph: Graph, robot: str):
    """live_view on a free port (defaults otherwise: 30 Hz per channel) and a foxglove.sdk.v1
    viewer subscribed to every channel it advertises (``live_viewer.Viewer``)."""
    from live_viewer import Viewer
    graph.start("live_view", "adaptive_control_ros", "live_view",
                ["-p", "port:=0", "-p", f"model:={robot}"])
    log_file, deadline = graph.logdir / "live_view.log", time.monotonic() + 60
    while "Foxglove: ws://" not in log_file.read_text():
        if time.monotonic() > deadline or graph.procs["live_view"].poll() is not None:
            raise RuntimeError(f"live_view did not start serving; see {log_file}")
        time.sleep(0.1)
    url = log_file.read_text().split("Foxglove: ", 1)[1].split()[0]
    return Viewer(url)


def _wait_for_loop(timeout: float = 60.0) -> None:
    """Until /plant/status reports steps > 0 (the plant publishes it once a wall second)."""
    import rclpy
    from std_msgs.msg import Float64MultiArray
    from msgs_schema import qos, topics
    from msgs_schema.layouts import PLANT_STATUS_LAYOUT
    rclpy.init()
    node = rclpy.create_node("bench_profile_trigger")
    steps = []
    node.create_subscription(
        Float64MultiArray, topics.PLANT_STATUS,
        lambda m: steps.append(PLANT_STATUS_LAYOUT.decode(m)["steps"][0]), qos.LOOP)
    deadline = time.monotonic() + timeout
    try:
        while not (steps and steps[-1] > 0) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.shutdown()


def _start_profilers(graph: Graph, workdir: Path, seconds: float) -> dict:
    """py-spy record (raw collapsed stacks) of every node, once the loop runs."""
    _wait_for_loop()
    procs = {}
    for label, proc in graph.procs.items():
        out = workdir / f"{label}.pyspy.txt"
        procs[label] = (subprocess.Popen(
            ["py-spy", "record", "--pid", str(proc.pid), "--duration", str(int(seconds)),
             "--rate", "500", "--format", "raw", "--output", str(out), "--nonblocking"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL), out)
    return procs


CATEGORIES = (
    # (category, substrings of a py-spy frame "function (file:line)"); the frame nearest the
    # leaf that matches decides
    ("law compute", ("adaptive.py", "pid_family.py", "regressor.py", "estimators.py")),
    ("observer update", ("observer.py",)),
    ("MuJoCo step", ("plant.py",)),
    ("reference generator", ("generators.py", "kinematics.py")),
    ("bag write (rosbags, MCAP)", ("rosbags/", "mcap/", "BagWriter.write")),
    ("logging", ("logging", "get_logger")),
    ("layout encode/decode", ("layouts.py",)),
    ("message fields (rosidl setters)", ("/msg/_",)),
    ("publish (serialise + DDS write)", ("Publisher.publish",)),
    ("take (DDS read + deserialise)", ("take_message", "handle.take", "_take")),
    ("executor (wait, dispatch)", ("executors.py", "spin_once")),
    ("node callbacks (Python glue)", ("_node.py", "bag_recorder.py", "runtime.py")),
)


def _category(stack: list[str]) -> str:
    if any("_bootstrap" in frame for frame in stack):
        return "start-up (imports)"
    for frame in reversed(stack):
        for name, keys in CATEGORIES:
            if any(k in frame for k in keys):
                return name
    return "other"


PROJECT_FRAMES = ("msgs_schema/", "plant_sim_ros/", "trajectory_ros/", "adaptive_control_ros/",
                  "rclpy/")


def _profile_summary(profilers: dict) -> dict:
    """Per node: share of samples per category, and the innermost project (or rclpy) functions
    with the largest shares (each sample counted once)."""
    summary = {}
    for label, (proc, out) in profilers.items():
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
        if not out.is_file():
            summary[label] = {"error": "py-spy wrote nothing"}
            continue
        total, by_cat, functions = 0, collections.Counter(), collections.Counter()
        for line in out.read_text().splitlines():
            stack_text, _, count = line.rpartition(" ")
            if not count.isdigit():
                continue
            frames, n = stack_text.split(";"), int(count)
            total += n
            by_cat[_category(frames)] += n
            inner = next((f for f in reversed(frames) if any(p in f for p in PROJECT_FRAMES)), frames[-1])
            functions[inner.split(":")[0] + ")"] += n
        summary[label] = {
            "samples": total,
            "categories": {k: v / total for k, v in by_cat.most_common()},
            "functions": [(k, v / total) for k, v in functions.most_common(10)],
        }
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="tr_robot", choices=tuple(ROBOT_CASES))
    parser.add_argument("--law", default="composite")
    parser.add_argument("--duration", type=float, default=8.0, help="sim seconds")
    parser.add_argument("--observer", action="store_true")
    parser.add_argument("--no-recorder", action="store_true",
                        help="a /joint_states probe in this process instead of the bag_recorder")
    parser.add_argument("--trajectory-sim-time", action="store_true",
                        help="trajectory_node with use_sim_time true (it then takes /clock, which "
                             "it does not read: the experiments' setting until issue 13)")
    parser.add_argument("--no-publish-ahead", action="store_true",
                        help="trajectory_node with publish_ahead false (on the critical path)")
    parser.add_argument("--composed", action="store_true",
                        help="trajectory, [observer,] controller and plant in one container "
                             "process (the recorder in its own)")
    parser.add_argument("--intra-process", action="store_true",
                        help="composed: the container's --use-intra-process-comms")
    parser.add_argument("--live-view", action="store_true",
                        help="live_view beside the graph, with a viewer subscribed to everything")
    parser.add_argument("--loop-env", nargs="+", default=[], metavar="NAME=VALUE",
                        help="environment variables of the loop nodes' processes only (e.g. "
                             "RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS)")
    parser.add_argument("--recorder-env", nargs="+", default=[], metavar="NAME=VALUE",
                        help="environment variables of the recorder's process only")
    parser.add_argument("--profile", type=float, default=0.0, metavar="S",
                        help="py-spy every node for S wall seconds")
    parser.add_argument("--workdir", type=Path, default=None)
    args = parser.parse_args()
    require_namespace()
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="lockstep_"))
    log(f"lockstep graph {args.robot} {args.law}{' + observer' if args.observer else ''}: "
        f"{args.duration} s sim in {workdir}")
    result = run_graph(args.robot, args.law, args.duration, args.observer, workdir, args.profile,
                       recorder=not args.no_recorder,
                       trajectory_sim_time=args.trajectory_sim_time,
                       publish_ahead=not args.no_publish_ahead, live_view=args.live_view,
                       composed=args.composed, intra_process=args.intra_process,
                       loop_env=dict(v.split("=", 1) for v in args.loop_env),
                       recorder_env=dict(v.split("=", 1) for v in args.recorder_env))
    result.update(loop_env=args.loop_env, live_view=args.live_view, robot=args.robot, law=args.law, observer=args.observer,
                  composed=args.composed, intra_process=args.intra_process,
                  recorder=not args.no_recorder, trajectory_sim_time=args.trajectory_sim_time,
                  publish_ahead=not args.no_publish_ahead,
                  duration_sim_s=args.duration, workdir=str(workdir))
    log(f"  {result['cycles_per_s']:.0f} cycles/s; CPU share {result['cpu_share']}")
    emit(result)


if __name__ == "__main__":
    main()
