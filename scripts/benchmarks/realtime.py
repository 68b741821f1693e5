"""Realtime mode: the plant steps on the wall clock (mode realtime; ``--wait``: its rclpy timer,
or polling, realtime_wait spin) with the trajectory and controller nodes of the TR-robot
composite case (or ``--robot``, ``--law``: a case of benchlib.ROBOT_CASES) in the loop; a
subscriber in this process takes /joint_states and keeps each message's arrival stamp (the
middleware's received_timestamp) and the plant's send stamp (source_timestamp), from 0.5 s after
the first effort command arrived (the loop closed) to the plant's stop, or to ``--duration`` + 1
wall seconds after the loop closed, when the plant is stopped (``wall_limited``: it missed ticks,
so its sim time lagged the wall clock). Reported per rate: the achieved rate, the period
between arrivals (median, p99, max) and its jitter |period - T| (p99), the periods longer than
1.5 T (missed ticks), the commands the controller computed per state and the periods between
two states in which no command arrived at the subscriber (missed commands, as this process
sees them). ``--per-minute`` also reports the rate, the p99 jitter and the missed commands of
each wall minute, and the resident memory (RSS) of the loop's processes once the loop closed
and at the end (the soak row, ``run_all.py --soak``). ``--sleep-floor S`` first measures the
machine's wake-up lateness for a thread that sleeps (``sleep_lateness``).

Run inside scripts/ns.sh (scripts/bench.sh does).
"""
from __future__ import annotations

import argparse
import re
import signal
import tempfile
from array import array
import time
from pathlib import Path

import numpy as np

from benchlib import (ROBOT_CASES, Graph, case_files, cpu_seconds, emit, log, require_namespace,
                      rss_kib, with_message_info)

STARTUP_S = 3.0
"""Sim (= wall) seconds the plant runs beyond --duration: discovery and the controller's first
command take up to a few seconds; only the periods after the loop closed are measured."""


def measure(rate_hz: float, duration: float, workdir: Path, composed: bool = False,
            wait: str = "timer", robot: str = "tr_robot", law: str = "composite",
            per_minute: bool = False, intra_process: bool = False) -> dict:
    """One realtime run at ``rate_hz`` of ``law`` on ``robot``'s case; ``composed``:
    trajectory, controller and the plant's tick in one container process; ``wait``: the
    plant's realtime_wait (timer or spin); ``per_minute``: figures per wall minute and the
    processes' RSS at the start and the end."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from msgs_schema import qos, topics

    period = 1.0 / rate_hz
    arrivals, sources = array("q"), array("q")  # ns; compact for a soak's millions
    rclpy.init()
    node = rclpy.create_node("bench_realtime_probe")

    def on_state(msg, info) -> None:
        arrivals.append(info["received_timestamp"])
        sources.append(info["source_timestamp"])

    with_message_info(node.create_subscription(JointState, topics.JOINT_STATES, on_state, qos.LOOP))
    commands = array("q")
    with_message_info(node.create_subscription(
        Float64MultiArray, topics.EFFORT_COMMANDS,
        lambda msg, info: commands.append(info["received_timestamp"]), qos.LOOP))
    # the arrival stamps are the middleware's, so the probe's own executor latency does not
    # enter them; the EventsExecutor (as the nodes) takes less of the CPU the loop needs
    executor = EventsExecutor()
    executor.add_node(node)
    graph = Graph(workdir / "logs")
    files = case_files(robot, law, workdir / "params")
    try:
        nodes = [
            ("trajectory", "trajectory_ros", "trajectory_node",
             ["--params-file", str(files["trajectory"])]),
            ("controller", "adaptive_control_ros", "controller_node",
             ["--params-file", str(files["controller"]),
              "-p", f"control_period:={period}",
              # newest state only: a controller slower than the plant skips stale ones
              "-p", "latest_state_only:=true"]),
            ("plant", "plant_sim_ros", "plant_node",
             ["--params-file", str(files["plant"]),
              "-p", "mode:=realtime", "-p", f"control_period:={period}",
              "-p", f"realtime_wait:={wait}",
              "-p", f"stop_after:={duration + STARTUP_S}",
              # trajectory, controller and this probe matched before the first tick: the
              # controller's first states all get references
              "-p", "wait_for_subscribers:=3"]),
        ]
        with graph:
            if composed:
                segments = ["--use-intra-process-comms"] if intra_process else []
                for _, package, exe, args in nodes:
                    segments += [f"{package}/{exe}", "--ros-args", *args, "--"]
                plant = graph.start("loop", "adaptive_control_ros", "container", segments[:-1],
                                    ros_args=False)
            else:
                for node_args in nodes[:2]:
                    graph.start(*node_args)
                time.sleep(3.0)  # the controller and the trajectory up before the plant runs
                plant = graph.start(*nodes[2])
            deadline = time.monotonic() + 60.0 + 3 * (duration + STARTUP_S)
            cpu = []  # (wall, CPU seconds) of the plant's process once the loop is closed
            memory = []  # (wall, {process: RSS KiB}) from 0.5 s after the loop closed
            while plant.poll() is None and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
                if commands:
                    now, used = time.monotonic(), cpu_seconds(plant.pid)
                    if cpu and now - cpu[0][0] > duration + 1.0:
                        break  # the wall time is up: a plant that misses ticks lags in sim time
                    if used is not None:
                        cpu.append((now, used))
                    if per_minute and cpu and now - cpu[0][0] >= 0.5 and (
                            not memory or now - memory[-1][0] >= 10.0):
                        sizes = {k: rss_kib(p.pid) for k, p in graph.procs.items()}
                        if all(v is not None for v in sizes.values()):
                            memory.append((now, sizes))
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            wall_limited = plant.poll() is None  # stopped here, before its stop_after
            if wall_limited:
                plant.send_signal(signal.SIGINT)
                plant.wait(timeout=30.0)
            rc = plant.returncode
    finally:
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    if (rc != 0 and not wall_limited) or not commands:
        raise RuntimeError(f"plant exited with {rc}, {len(commands)} commands seen; logs in {graph.logdir}")
    controller_log = (graph.logdir / ("loop.log" if composed else "controller.log")).read_text()
    start = commands[0] * 1e-9 + 0.5
    arrival, command = np.array(arrivals) * 1e-9, np.array(commands) * 1e-9
    extra = {}
    if per_minute:
        extra["per_minute"] = _minutes(arrival, command, period, start)
        extra["rss_kib"] = {"start": memory[0][1], "end": memory[-1][1],
                            "seconds_between": memory[-1][0] - memory[0][0],
                            "samples": [[t - memory[0][0], m] for t, m in memory]} if memory else None
    return _periods(arrival, np.array(sources) * 1e-9, period, start, command) | extra | {
        "robot": robot, "law": law, "wall_limited": wall_limited,
        "rate_hz": rate_hz, "duration_sim_s": duration, "composed": composed, "wait": wait,
        "intra_process": intra_process,
        "plant_process_cores": ((cpu[-1][1] - cpu[0][1]) / (cpu[-1][0] - cpu[0][0])
                                if len(cpu) > 1 and cpu[-1][0] > cpu[0][0] else None),
        "watchdog_outages": _watchdog_outages(controller_log, commands[0] * 1e-9),
    }


def _watchdog_outages(log: str, first_command: float) -> int:
    """The plant's "no command for ..." warnings (one per outage) logged after the first
    command arrived (system-clock seconds, as the log's stamps): the wait for the controller's
    first command at start-up is no outage."""
    stamps = re.findall(r"\[WARN\] \[([\d.]+)\] \[plant\]: no command for", log)
    return sum(float(t) > first_command for t in stamps)


def _missed_commands(arrival: np.ndarray, command: np.ndarray) -> int:
    """Periods between consecutive state arrivals in which no command arrived (the command
    answering a state comes before the next state, or the plant steps on an older one)."""
    answered = np.searchsorted(command, arrival[1:]) - np.searchsorted(command, arrival[:-1])
    return int(np.sum(answered == 0))


def _minutes(arrival: np.ndarray, command: np.ndarray, period: float, start: float) -> list[dict]:
    """Rate, p99 jitter and missed commands of each whole wall minute from ``start``."""
    rows, t0 = [], start
    while t0 + 60.0 <= arrival[-1] + 1e-9:
        inside = arrival[(arrival >= t0) & (arrival < t0 + 60.0)]
        if inside.size < 10:
            break
        jitter = np.abs(np.diff(inside) - period)
        rows.append({"minute": len(rows) + 1, "states": int(inside.size),
                     "achieved_rate_hz": (inside.size - 1) / float(inside[-1] - inside[0]),
                     "jitter_p99_us": float(np.percentile(jitter, 99) * 1e6),
                     "missed_ticks": int(np.sum(np.diff(inside) > 1.5 * period)),
                     "missed_commands": _missed_commands(inside, command)})
        t0 += 60.0
    return rows


def _periods(arrival: np.ndarray, source: np.ndarray, period: float, start: float,
             command: np.ndarray) -> dict:
    """Arrival periods from ``start`` (0.5 s after the first command: the loop is closed)."""
    keep = arrival >= start
    arrival, source = arrival[keep], source[keep]
    if arrival.size < 10:
        raise RuntimeError(f"only {arrival.size} states after the loop closed")
    dt, ds = np.diff(arrival), np.diff(source)
    jitter = np.abs(dt - period)
    return {
        "states": int(arrival.size),
        "achieved_rate_hz": (arrival.size - 1) / float(arrival[-1] - arrival[0]),
        "period_us": {"median": float(np.median(dt) * 1e6), "p99": float(np.percentile(dt, 99) * 1e6),
                      "max": float(dt.max() * 1e6)},
        "jitter_p99_us": float(np.percentile(jitter, 99) * 1e6),
        "jitter_p50_us": float(np.median(jitter) * 1e6),
        "send_jitter_p99_us": float(np.percentile(np.abs(ds - period), 99) * 1e6),
        "missed_ticks": int(np.sum(dt > 1.5 * period)),
        "missed_commands": _missed_commands(arrival, command),
        "commands_per_state": float(np.sum((command >= arrival[0]) & (command <= arrival[-1]))
                                    / (arrival.size - 1)),
    }


def sleep_lateness(rate_hz: float, seconds: float) -> dict:
    """The machine's floor for a thread that sleeps: this process alone sleeps to each absolute
    deadline k T of the steady clock (``time.sleep`` of what is left) for ``seconds`` and keeps
    how late it woke (us; missed deadlines skipped, as the plant's timer does)."""
    period = 1.0 / rate_hz
    late = []
    deadline = time.monotonic() + period
    end = deadline + seconds
    while deadline < end:
        left = deadline - time.monotonic()
        if left > 0.0:
            time.sleep(left)
        now = time.monotonic()
        late.append(now - deadline)
        deadline += period * (1 + int((now - deadline) // period))
    late_us = np.array(late) * 1e6
    return {"rate_hz": rate_hz, "seconds": seconds, "wakeups": int(late_us.size),
            "lateness_p50_us": float(np.median(late_us)),
            "lateness_p99_us": float(np.percentile(late_us, 99)),
            "lateness_max_us": float(late_us.max()),
            "share_over_500_us": float(np.mean(late_us > 500.0))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[500.0, 1000.0])
    parser.add_argument("--duration", type=float, default=6.0, help="sim (= wall) seconds")
    parser.add_argument("--workdir", type=Path, default=None)
    parser.add_argument("--composed", action="store_true",
                        help="trajectory, controller and plant in one container process")
    parser.add_argument("--intra-process", action="store_true",
                        help="composed: the container's --use-intra-process-comms")
    parser.add_argument("--wait", choices=("timer", "spin"), default="timer",
                        help="the plant's realtime_wait: an rclpy timer, or polling")
    parser.add_argument("--robot", default="tr_robot", choices=tuple(ROBOT_CASES))
    parser.add_argument("--law", default="composite")
    parser.add_argument("--per-minute", action="store_true",
                        help="rate, jitter and missed commands per wall minute; the processes' "
                             "RSS at the start and the end (the soak)")
    parser.add_argument("--sleep-floor", type=float, default=0.0, metavar="SECONDS",
                        help="first measure how late this process wakes from sleeping to "
                             "500 Hz deadlines, alone, for SECONDS")
    args = parser.parse_args()
    require_namespace()
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="realtime_"))
    results, floor = [], None
    if args.sleep_floor > 0.0:
        floor = sleep_lateness(500.0, args.sleep_floor)
        log(f"sleeping to 500 Hz deadlines: p99 lateness {floor['lateness_p99_us']:.0f} us")
    for rate in args.rates:
        log(f"realtime {args.robot} {args.law} {rate:g} Hz, {args.duration} s"
            f"{' composed' if args.composed else ''}"
            f"{', intra-process' if args.intra_process else ''}, realtime_wait {args.wait}")
        r = measure(rate, args.duration, workdir / f"{rate:g}Hz", args.composed, args.wait,
                    args.robot, args.law, args.per_minute, args.intra_process)
        log(f"  {r['achieved_rate_hz']:.1f} Hz, jitter p99 {r['jitter_p99_us']:.0f} us, "
            f"send-side {r['send_jitter_p99_us']:.0f} us, missed ticks {r['missed_ticks']}, "
            f"missed commands {r['missed_commands']}, plant's "
            f"process {r['plant_process_cores'] or 0.0:.2f} cores")
        results.append(r)
    emit({"runs": results} | ({"sleep_floor": floor} if floor else {}))


if __name__ == "__main__":
    main()
