"""Helpers for ROS graph tests: start installed nodes as ``ros2 run`` would, wait on topics.

Graph tests run where DDS discovery cannot leave the machine: inside the loopback-only
namespace of ``scripts/ns.sh`` (``scripts/test.sh`` puts the whole suite there), or wherever
discovery is limited to this host (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` without static
peers: what the repository's conftest.py sets for ``colcon test`` and a plain ``pytest`` unless
the environment names another range). ``require_isolated_network`` skips them elsewhere, with
the reason (``GRAPH_SKIP``), which conftest.py counts in the run's summary.
"""
from __future__ import annotations

import itertools
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Callable, Iterator, Sequence

from ament_index_python.packages import get_package_prefix


DOMAIN_IDS = range(1, 102)
"""ROS_DOMAIN_IDs handed to test modules: 0-101 keep Fast DDS's ports (7400 + 250 d + ...) below
Linux's ephemeral port range."""


def domain_ids(taken: int, share: int = 0, shares: int = 1) -> Iterator[int]:
    """ROS_DOMAIN_IDs for successive test modules, never ``taken`` (the suite's own), each one
    different from the previous ones of its cycle; with ``shares`` parallel runners (pytest-xdist
    workers) runner ``share`` draws from its own residue class, so no two runners meet."""
    return itertools.cycle([d for d in DOMAIN_IDS if d != taken and d % shares == share])


def isolated_network() -> bool:
    """True when loopback is the only network interface (a fresh network namespace).

    /proc/net/dev lists the interfaces of this process's network namespace (/sys/class/net
    may still show the host's)."""
    with open("/proc/net/dev") as f:
        names = [line.split(":")[0].strip() for line in f.readlines()[2:]]
    return names == ["lo"]


def localhost_discovery() -> bool:
    """True when DDS discovery is limited to this host (ROS 2 Jazzy's
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and no ``ROS_STATIC_PEERS``)."""
    return (os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
            and not os.environ.get("ROS_STATIC_PEERS"))


GRAPH_SKIP = "ROS graph test"
"""The start of the reason every skipped graph test gives."""


def require_isolated_network() -> None:
    """Skip the calling graph test unless discovery stays on this machine (a loopback-only
    namespace, or localhost discovery)."""
    import pytest

    if not (isolated_network() or localhost_discovery()):
        pytest.skip(f"{GRAPH_SKIP}: discovery may leave the machine (ROS_AUTOMATIC_DISCOVERY_RANGE="
                    f"{os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '')!r}, ROS_STATIC_PEERS="
                    f"{os.environ.get('ROS_STATIC_PEERS', '')!r}): set LOCALHOST, or run "
                    "scripts/test.sh (loopback-only namespace)")


def rclpy_for_module():
    """Body of a module-scoped pytest fixture of the ROS graph tests: the isolation check, then
    rclpy initialised for the module's tests and shut down after them::

        ros = pytest.fixture(scope="module")(rclpy_for_module)
    """
    import rclpy

    require_isolated_network()
    rclpy.init()
    yield
    rclpy.shutdown()


def executable(package: str, name: str) -> Path:
    """``<prefix>/lib/<package>/<name>``: where ``ros2 run`` finds an executable."""
    path = Path(get_package_prefix(package)) / "lib" / package / name
    if not path.is_file():
        raise FileNotFoundError(f"no executable {name} in {package}: {path}")
    return path


class NodeProcess:
    """An installed node started in its own process; stopped with SIGINT on exit."""

    def __init__(self, package: str, name: str, args: Sequence[str] = (), log: Path | None = None):
        self.cmd = [str(executable(package, name)), *args]
        self.log = log
        self.proc: subprocess.Popen | None = None

    def __enter__(self) -> "NodeProcess":
        out = open(self.log, "w") if self.log else subprocess.DEVNULL
        self.proc = subprocess.Popen(self.cmd, stdout=out, stderr=subprocess.STDOUT)
        return self

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, then SIGKILL after ``timeout`` s; returns the exit code."""
        if self.proc is None:
            return 0
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode

    def __exit__(self, *exc) -> None:
        self.stop()


def spin_until(node, condition: Callable[[], bool], timeout: float, executor=None) -> bool:
    """Spin ``node`` until ``condition()`` holds or ``timeout`` wall seconds pass."""
    import rclpy

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        if executor is None:
            rclpy.spin_once(node, timeout_sec=0.05)
        else:
            executor.spin_once(timeout_sec=0.05)
    return condition()


def wait_matched(node, timeout: float, publishers=(), subscriptions=(), executor=None,
                 what: str = "") -> None:
    """Spin until both ends of every connection have matched: each of ``publishers`` counts a
    matched subscription and each of ``subscriptions`` a matched publisher (the reader's own
    count, ``Subscription.get_publisher_count``: a volatile reader drops what a writer sent
    before the reader matched it). Raises AssertionError naming the unmatched topics after
    ``timeout`` wall seconds (an upper bound, not a window)."""

    def unmatched():
        return ([p.topic_name for p in publishers if p.get_subscription_count() == 0]
                + [s.topic_name for s in subscriptions if s.get_publisher_count() == 0])

    if not spin_until(node, lambda: not unmatched(), timeout, executor):
        raise AssertionError(f"not matched within {timeout} s: {unmatched()} {what}".rstrip())
