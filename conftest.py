"""Suite-wide isolation: every test module runs on a ROS_DOMAIN_ID of its own.

The module's rclpy context (``msgs_schema.testing.rclpy_for_module``) and every process its tests
start inherit the variable, so no test sees a participant that an earlier module's process left
in discovery (seen: a recorder test counting a publisher of the previous module), and test files
run in parallel (scripts/test.sh: pytest-xdist, one file per worker at a time) never meet.
Inside one module, each test stops and waits for the processes it started, and graph look-ups
filter by node name.
"""
import os

import pytest

from msgs_schema.testing import domain_ids

# pytest-xdist runs test files in parallel worker processes gw0, gw1, ...: each its own domains
_DOMAINS = domain_ids(int(os.environ.get("ROS_DOMAIN_ID", "0")),
                      int(os.environ.get("PYTEST_XDIST_WORKER", "gw0")[2:]),
                      int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))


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
