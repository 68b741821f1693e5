"""A pytest run outside scripts/test.sh (colcon test, a plain pytest) runs the graph tests with
localhost discovery, which conftest.py sets, and a run that skips them (discovery not limited
to this machine) counts and names them in its summary: never a green line that tested nothing
of the graph."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GRAPH_TEST = '''
import os
import pytest
from msgs_schema import testing

testing.isolated_network = lambda: False  # as on a host, outside scripts/ns.sh's namespace
pytestmark = pytest.mark.ros


def test_graph():
    testing.require_isolated_network()
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert 1 <= int(os.environ["ROS_DOMAIN_ID"]) <= 101
'''


def run_pytest(tmp_path, **env):
    """The repository's conftest.py and pytest.ini over one graph test, in a fresh pytest."""
    for name in ("conftest.py", "pytest.ini"):
        shutil.copy(ROOT / name, tmp_path / name)
    (tmp_path / "test_one_graph_test.py").write_text(GRAPH_TEST)
    clean = {k: v for k, v in os.environ.items()
             if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS")
             and not k.startswith(("PYTEST_", "COV_"))}
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider",
                           "test_one_graph_test.py"], cwd=tmp_path, env={**clean, **env},
                          capture_output=True, text=True, timeout=120)


def test_the_graph_tests_run_with_localhost_discovery_by_default(tmp_path):
    run = run_pytest(tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "ROS graph tests: 1 ran, 0 skipped" in run.stdout, run.stdout


def test_a_run_that_skips_them_counts_and_names_them_with_the_reason(tmp_path):
    run = run_pytest(tmp_path, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "ROS graph tests: 0 ran, 1 skipped" in run.stdout, run.stdout
    assert ("SKIPPED test_one_graph_test.py::test_graph: ROS graph test: discovery may leave the "
            "machine (ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET'") in run.stdout, run.stdout
