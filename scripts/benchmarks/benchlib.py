"""Shared helpers of the benchmark programs (scripts/benchmarks): statistics, the machine, the
project's config files, node processes and their CPU time.

Every benchmark prints one JSON object on stdout (its figures) and its progress on stderr.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterable, Optional

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CONFIG = {
    "plant": ROOT / "plant_sim_ros" / "config",
    "trajectory": ROOT / "trajectory_ros" / "config",
    "controller": ROOT / "adaptive_control_ros" / "config",
}
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def emit(result: dict) -> None:
    """The benchmark's figures as one JSON object on stdout."""
    json.dump(result, sys.stdout, indent=1)
    print()


def stats_us(samples_s: Iterable[float]) -> dict:
    """Median, p99, mean, min and max of durations in seconds, in microseconds."""
    a = np.asarray(list(samples_s), dtype=float) * 1e6
    return {
        "n": int(a.size), "median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)),
        "mean_us": float(a.mean()), "min_us": float(a.min()), "max_us": float(a.max()),
    }


def machine() -> dict:
    """nproc, CPU model, versions and the load at the time of the run."""
    import numpy
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        from importlib.metadata import version
        rclpy_version = version("ros-jazzy-rclpy")
    except Exception:  # noqa: BLE001 (a version string only)
        rclpy_version = "unknown"
    import mujoco
    import pinocchio
    import scipy
    return {
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "nproc": os.cpu_count(), "cpu": model,
        "python": platform.python_version(), "rclpy": rclpy_version, "numpy": numpy.__version__,
        "scipy": scipy.__version__, "pinocchio": pinocchio.__version__,
        "mujoco": mujoco.__version__,
        "loadavg": list(os.getloadavg()),
        "rmw": os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp (default)"),
    }


def config(kind: str, name: str) -> Path:
    path = CONFIG[kind] / f"{name}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"no {kind} config {path}")
    return path


def ros_parameters(path: Path) -> dict:
    """The ``ros__parameters`` of a parameter file (its one node entry)."""
    import yaml
    data = yaml.safe_load(path.read_text())
    (entry,) = data.values()
    return dict(entry["ros__parameters"])


def cpu_seconds(pid: int) -> Optional[float]:
    """User + system CPU seconds of a live process (None once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


class Graph:
    """Installed nodes started as ``ros2 run`` starts them, stopped with SIGINT; their CPU time
    is sampled every ``period`` s (``samples``: wall time, then CPU seconds per node)."""

    def __init__(self, logdir: Path):
        self.logdir = logdir
        logdir.mkdir(parents=True, exist_ok=True)
        self.procs: dict[str, subprocess.Popen] = {}
        self.samples: list[tuple[float, dict[str, Optional[float]]]] = []

    def start(self, label: str, package: str, exe: str, args: list[str],
              ros_args: bool = True, env: Optional[dict] = None) -> subprocess.Popen:
        """``exe --ros-args ARGS`` (``ros_args=False``: ``exe ARGS``, e.g. a container);
        ``env``: variables set for this process only."""
        from msgs_schema.testing import executable
        out = open(self.logdir / f"{label}.log", "w")
        proc = subprocess.Popen([str(executable(package, exe)), *(["--ros-args"] if ros_args
                                                                   else []), *args],
                                stdout=out, stderr=subprocess.STDOUT,
                                env=None if not env else {**os.environ, **env})
        self.procs[label] = proc
        return proc

    def sample(self) -> None:
        self.samples.append((time.monotonic(),
                             {k: cpu_seconds(p.pid) for k, p in self.procs.items()}))

    def wait(self, label: str, timeout: float, period: float = 0.25, idle=time.sleep) -> int:
        """Sample CPU times every ``period`` s (``idle(period)`` in between) until node
        ``label`` exits; its exit code."""
        proc, deadline = self.procs[label], time.monotonic() + timeout
        while proc.poll() is None:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{label} did not finish within {timeout} s; logs in {self.logdir}")
            dead = [k for k, p in self.procs.items() if p.poll() is not None]
            if dead:
                raise RuntimeError(f"{', '.join(dead)} exited before {label}; logs in {self.logdir}")
            self.sample()
            idle(period)
        return proc.returncode

    def cpu_share(self, t0: float, t1: float) -> dict[str, float]:
        """CPU seconds per wall second of each node between the samples nearest t0 and t1."""
        inside = [s for s in self.samples if t0 <= s[0] <= t1]
        if len(inside) < 2:
            return {}
        (ta, a), (tb, b) = inside[0], inside[-1]
        return {k: (b[k] - a[k]) / (tb - ta) for k in a if a[k] is not None and b.get(k) is not None}

    def stop(self, timeout: float = 10.0) -> dict[str, int]:
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(2)
        codes = {}
        for label, proc in self.procs.items():
            try:
                codes[label] = proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                codes[label] = proc.wait()
        return codes

    def __enter__(self) -> "Graph":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def with_message_info(subscription):
    """Make rclpy's EventsExecutor pass ``subscription``'s message info: it does for a
    subscription whose callback type is WithMessageInfo (rclpy 7.1: as one ``(msg, info)``
    tuple), so the callback is wrapped to take that tuple or the two arguments of rclpy's Python
    executors. The subscription, for chaining."""
    from rclpy.subscription import Subscription
    callback = subscription.callback

    def either(msg, info=None):
        if info is None:
            msg, info = msg
        return callback(msg, info)

    subscription.callback = either
    subscription._callback_type = Subscription.CallbackType.WithMessageInfo
    return subscription


def require_namespace() -> None:
    """ROS benchmarks run only in the loopback-only namespace of scripts/ns.sh."""
    from msgs_schema.testing import isolated_network
    if not isolated_network():
        sys.exit("this benchmark starts ROS processes: run it through scripts/bench.sh "
                 "(or scripts/ns.sh), in the loopback-only namespace")


# -- in-process closed loops (no ROS) -----------------------------------------------------------
ROBOT_CASES = {
    # robot: (plant config, trajectory config, controller config prefix); a missing plant
    # config is the model alone (``plant_values``), a missing controller config the law's
    # defaults with BENCH_GAINS (``law_values``)
    "arm3": ("arm3_choi", "arm_lines", "arm3"),
    "tr_robot": ("tr_robot", "tr_circle", "tr"),
    "xy_table": ("xy_table", "xy_circle", "xy"),
    "ur5": ("ur5", "ur5_fourier", "ur5"),
    "panda": ("panda", "panda_fourier", "panda"),
}
SCALE_ROBOTS = ("tr_robot", "arm3", "ur5", "panda")
"""The cost at scale (issue 25): 2, 3, 6 and 7 joints; 3, 16, 36 and 50 parameters."""
BENCH_GAINS = {
    # Gains of the (law, robot) pairs without a package config file whose default gains the
    # law refuses at T = 1 ms: the PID family's own "clamp" to the sampled-data limit, and on
    # the 1000x lighter XY-table gains scaled to its inertia. A step's cost does not depend on
    # the values. The direct law's default Gamma = 1000 (the TR-robot's) makes arm3 diverge.
    ("direct", "arm3"): {"gamma": (10.0,)},
    ("autotuning_pid", "tr_robot"): {"limit_action": "clamp"},
    ("self_tuning", "tr_robot"): {"limit_action": "clamp"},
    ("pid", "xy_table"): {"K": (0.01,), "gamma": 10.0, "limit_action": "clamp"},
    ("autotuning_pid", "xy_table"): {"K": (0.01,), "gamma": 10.0, "K_max": (0.1,),
                                     "limit_action": "clamp"},
    ("robust", "xy_table"): {"k0": 0.1, "k": 100.0, "limit_action": "clamp"},
    ("self_tuning", "xy_table"): {"l1_initial": 0.1, "l1_max": 0.12, "limit_action": "clamp"},
}


def law_values(law: str, robot: str) -> tuple[dict, str]:
    """(controller_node parameter values, source) of ``law`` on ``robot``: the package config
    file where there is one, else the law's defaults with the BENCH_GAINS overrides."""
    path = CONFIG["controller"] / f"{ROBOT_CASES[robot][2]}_{law}.yaml"
    if path.is_file():
        return ros_parameters(path), path.name
    values, source = dict(BENCH_GAINS.get((law, robot), {})), "defaults"
    if values:
        source += " + " + ", ".join(f"{k}={v}" for k, v in values.items())
    return {"controller": law, "model": robot, **values}, source


def law_gains(law: str, robot: str):
    """(law class, gains, source) of ``law_values``, as controller_node builds them
    (``build.build_law``; refused gains raise ``GainsRefused``)."""
    from adaptive_control_ros.build import build_law
    values, source = law_values(law, robot)
    built = build_law(values)
    return type(built), built.gains, source


def plant_values(robot: str) -> dict:
    """plant_node parameter values of the robot's case: its package config, else the model
    alone (``model: robot``); the plant starts on the reference where they give no initial
    position."""
    from adaptive_control_ros.build import build_reference
    plant_cfg, traj_cfg, _ = ROBOT_CASES[robot]
    path = CONFIG["plant"] / f"{plant_cfg}.yaml"
    values = ros_parameters(path) if path.is_file() else {"model": robot}
    if not values.get("initial_position"):
        reference = build_reference(ros_parameters(config("trajectory", traj_cfg)))
        values["initial_position"] = [float(x) for x in reference(0.0)[0]]
    return values


def closed_loop_case(robot: str):
    """(plant, reference) of the robot's case (``plant_values``, its trajectory config) built
    as plant_node and trajectory_node build them (``build_plant``, ``build_reference``)."""
    from adaptive_control_ros.build import build_plant, build_reference
    reference = build_reference(ros_parameters(config("trajectory", ROBOT_CASES[robot][1])))
    return build_plant(plant_values(robot)), reference


def write_params(path: Path, values: dict) -> Path:
    """A params file of one node's ``values`` (for every node: ``/**``), for a graph run of
    a case without a package config file."""
    import yaml
    path.parent.mkdir(parents=True, exist_ok=True)
    plain = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": plain}}))
    return path


def case_files(robot: str, law: str, directory: Path) -> dict[str, Path]:
    """The params files of a graph run of ``law`` on ``robot``'s case: plant, trajectory,
    controller; the package config where there is one, else ``plant_values`` or
    ``law_values`` written into ``directory``."""
    plant_cfg, traj_cfg, prefix = ROBOT_CASES[robot]
    files = {"trajectory": config("trajectory", traj_cfg)}
    path = CONFIG["plant"] / f"{plant_cfg}.yaml"
    files["plant"] = path if path.is_file() else write_params(directory / "plant.yaml",
                                                               plant_values(robot))
    path = CONFIG["controller"] / f"{prefix}_{law}.yaml"
    files["controller"] = path if path.is_file() else write_params(
        directory / f"controller_{law}.yaml", law_values(law, robot)[0])
    return files


def rss_kib(pid: int) -> Optional[int]:
    """Resident set size of a live process in KiB (/proc/PID/status VmRSS; None once gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return None
