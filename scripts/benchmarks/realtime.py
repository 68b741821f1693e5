"""Realtime mode: the plant steps on the wall clock (mode realtime; ``--wait``: its rclpy timer,
or polling, realtime_wait spin) with the trajectory and controller nodes of the TR-robot
composite case in the loop; a subscriber in this process takes /joint_states and keeps each
message's arrival stamp (the middleware's received_timestamp) and the plant's send stamp
(source_timestamp), from 0.5 s after the first effort command arrived (the loop closed) to the
plant's stop. Reported per rate: the achieved rate, the period
between arrivals (median, p99, max) and its jitter |period - T| (p99), the periods longer than
1.5 T (missed ticks), and the commands the controller computed per state. ``--sleep-floor S``
first measures the machine's wake-up lateness for a thread that sleeps (``sleep_lateness``).

Run inside scripts/ns.sh (scripts/bench.sh does).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from benchlib import Graph, config, cpu_seconds, emit, log, require_namespace, with_message_info

STARTUP_S = 3.0
"""Sim (= wall) seconds the plant runs beyond --duration: discovery and the controller's first
command take up to a few seconds; only the periods after the loop closed are measured."""


def measure(rate_hz: float, duration: float, workdir: Path, composed: bool = False,
            wait: str = "timer") -> dict:
    """One realtime run at ``rate_hz``; ``composed``: trajectory, controller and the plant's
    tick in one container process; ``wait``: the plant's realtime_wait (timer or spin)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from msgs_schema import qos, topics

    period = 1.0 / rate_hz
    arrivals, sources = [], []
    rclpy.init()
    node = rclpy.create_node("bench_realtime_probe")

    def on_state(msg, info) -> None:
        arrivals.append(info["received_timestamp"])
        sources.append(info["source_timestamp"])

    with_message_info(node.create_subscription(JointState, topics.JOINT_STATES, on_state, qos.LOOP))
    commands = []
    with_message_info(node.create_subscription(
        Float64MultiArray, topics.EFFORT_COMMANDS,
        lambda msg, info: commands.append(info["received_timestamp"]), qos.LOOP))
    # the arrival stamps are the middleware's, so the probe's own executor latency does not
    # enter them; the EventsExecutor (as the nodes) takes less of the CPU the loop needs
    executor = EventsExecutor()
    executor.add_node(node)
    graph = Graph(workdir / "logs")
    try:
        nodes = [
            ("trajectory", "trajectory_ros", "trajectory_node",
             ["--params-file", str(config("trajectory", "tr_circle"))]),
            ("controller", "adaptive_control_ros", "controller_node",
             ["--params-file", str(config("controller", "tr_composite")),
              "-p", f"control_period:={period}",
              # newest state only: a controller slower than the plant skips stale ones
              "-p", "latest_state_only:=true"]),
            ("plant", "plant_sim_ros", "plant_node",
             ["--params-file", str(config("plant", "tr_robot")),
              "-p", "mode:=realtime", "-p", f"control_period:={period}",
              "-p", f"realtime_wait:={wait}",
              "-p", f"stop_after:={duration + STARTUP_S}",
              # trajectory, controller and this probe matched before the first tick: the
              # controller's first states all get references
              "-p", "wait_for_subscribers:=3"]),
        ]
        with graph:
            if composed:
                segments = []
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
            while plant.poll() is None and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
                if commands:
                    used = cpu_seconds(plant.pid)
                    if used is not None:
                        cpu.append((time.monotonic(), used))
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            if plant.poll() is None:
                raise TimeoutError(f"the realtime plant did not stop; logs in {graph.logdir}")
            rc = plant.returncode
    finally:
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    if rc != 0 or not commands:
        raise RuntimeError(f"plant exited with {rc}, {len(commands)} commands seen; logs in {graph.logdir}")
    controller_log = (graph.logdir / ("loop.log" if composed else "controller.log")).read_text()
    start = commands[0] * 1e-9 + 0.5
    return _periods(np.array(arrivals) * 1e-9, np.array(sources) * 1e-9, period, start) | {
        "rate_hz": rate_hz, "duration_sim_s": duration, "composed": composed, "wait": wait,
        "plant_process_cores": ((cpu[-1][1] - cpu[0][1]) / (cpu[-1][0] - cpu[0][0])
                                if len(cpu) > 1 and cpu[-1][0] > cpu[0][0] else None),
        "controller_errors": controller_log.count("no command"),
    }


def _periods(arrival: np.ndarray, source: np.ndarray, period: float, start: float) -> dict:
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
    parser.add_argument("--wait", choices=("timer", "spin"), default="timer",
                        help="the plant's realtime_wait: an rclpy timer, or polling")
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
        log(f"realtime {rate:g} Hz, {args.duration} s{' composed' if args.composed else ''}, "
            f"realtime_wait {args.wait}")
        r = measure(rate, args.duration, workdir / f"{rate:g}Hz", args.composed, args.wait)
        log(f"  {r['achieved_rate_hz']:.1f} Hz, jitter p99 {r['jitter_p99_us']:.0f} us, "
            f"send-side {r['send_jitter_p99_us']:.0f} us, missed {r['missed_ticks']}, plant's "
            f"process {r['plant_process_cores'] or 0.0:.2f} cores")
        results.append(r)
    emit({"runs": results} | ({"sleep_floor": floor} if floor else {}))


if __name__ == "__main__":
    main()
