"""Suite-wide isolation: localhost discovery, and every test module on a ROS_DOMAIN_ID of its own.

``scripts/test.sh`` runs the suite in a loopback-only namespace; ``colcon test`` (each package's
tests, the four packages at once, from their own directories) and a plain ``pytest`` run it on
the host, with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` set here unless the environment names
a range: the graph tests run there too, and nothing is discovered beyond this machine. With
another range they are skipped with the reason, and the summary counts and names them
(``pytest_terminal_summary``).

The module's rclpy context (``msgs_schema.testing.rclpy_for_module``) and every process its tests
start inherit ROS_DOMAIN_ID, so no test sees a participant that an earlier module's process left
in discovery (seen: a recorder test counting a publisher of the previous module), and test files
run in parallel (scripts/test.sh: pytest-xdist, one file per worker at a time; colcon test: one
pytest per package) never meet. Inside one module, each test stops and waits for the processes
it started, and graph look-ups filter by node name.
"""
import os
from pathlib import Path

import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # before any rclpy.init

from msgs_schema.testing import GRAPH_SKIP, domain_ids  # noqa: E402

PACKAGES = ("msgs_schema", "plant_sim_ros", "trajectory_ros", "adaptive_control_ros")


def _share() -> tuple[int, int]:
    """(share, shares) of the domain IDs for this pytest process: pytest-xdist's workers gw0,
    gw1, ... each draw their own; colcon test runs one pytest per package at once, from the
    package's directory, so each package draws its own too."""
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0")[2:])
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    here = Path.cwd()
    if here.name in PACKAGES and (here / "package.xml").is_file():
        return PACKAGES.index(here.name) * workers + worker, len(PACKAGES) * workers
    return worker, workers


_DOMAINS = domain_ids(int(os.environ.get("ROS_DOMAIN_ID", "0")), *_share())


@pytest.fixture(scope="module", autouse=True)
def ros_domain_of_its_own():
    """Autouse module fixtures run before the module's other fixtures (rclpy.init among them)."""
    previous = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(next(_DOMAINS))
    yield
    if previous is None:
        os.environ.pop("ROS_DOMAIN_ID", None)
    else:
        os.environ["ROS_DOMAIN_ID"] = previous


def pytest_terminal_summary(terminalreporter):
    """How many ROS graph tests (marked ``ros``, or skipped as one) ran, and each skipped one
    with its reason: a run that skipped the graph says so, never a plain green line."""
    ran, skipped = set(), {}
    for outcome in ("passed", "failed", "error", "skipped"):
        for report in terminalreporter.stats.get(outcome, []):
            if not hasattr(report, "nodeid"):
                continue
            skip = outcome == "skipped" and isinstance(report.longrepr, tuple)
            reason = report.longrepr[2] if skip else ""
            marked = "ros" in getattr(report, "keywords", {})
            if not marked and not reason.startswith(f"Skipped: {GRAPH_SKIP}"):
                continue
            if outcome == "skipped":
                skipped[report.nodeid] = reason.removeprefix("Skipped: ")
            elif report.when == "call" or outcome in ("failed", "error"):
                ran.add(report.nodeid)
    if not ran and not skipped:
        return
    terminalreporter.write_sep(
        "-", f"ROS graph tests: {len(ran - set(skipped))} ran, {len(skipped)} skipped")
    for nodeid, reason in sorted(skipped.items()):
        terminalreporter.write_line(f"SKIPPED {nodeid}: {reason}")
