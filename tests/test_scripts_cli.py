"""The command-line entry points answer as ros2's do: ``--help`` on every installed executable
and every user-facing script prints its usage and exits 0 without starting anything (nothing is
written to the working folder); ros2run.sh names what is installed when a package or an
executable is misspelt, and a missing params file in one line."""
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["plant_sim_ros", "trajectory_ros", "adaptive_control_ros"]
EXECUTABLES = sorted(p for pkg in PACKAGES for p in (ROOT / "install" / pkg / "lib" / pkg).iterdir()
                     if p.is_file())
SCRIPTS = ["topic.sh", "node.sh", "param.sh", "bag.sh", "ros2run.sh", "render.sh"]

pytestmark = pytest.mark.processes


def _run(cmd, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("exe", EXECUTABLES, ids=lambda p: p.name)
def test_every_executable_answers_help(exe, tmp_path):
    out = _run([str(exe), "--help"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith(f"usage: {exe.name}"), out.stdout
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_script_answers_help(script, tmp_path):
    out = _run([str(ROOT / "scripts" / script), "--help"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout and "unknown" not in out.stdout + out.stderr
    assert list(tmp_path.iterdir()) == []


def test_ros2run_names_what_is_installed(tmp_path):
    exe = _run([str(ROOT / "scripts/ros2run.sh"), "adaptive_control_ros", "controler_node"],
               tmp_path)
    assert exe.returncode == 1
    assert exe.stderr.startswith("ros2run.sh: no executable controler_node in package "
                                 "adaptive_control_ros (executables: ")
    assert " controller_node " in exe.stderr and "scripts/setup.sh" not in exe.stderr
    pkg = _run([str(ROOT / "scripts/ros2run.sh"), "adaptive_control", "controller_node"], tmp_path)
    assert pkg.returncode == 1 and pkg.stderr.strip() == (
        "ros2run.sh: no package adaptive_control (packages with executables: "
        "adaptive_control_ros plant_sim_ros trajectory_ros)")
    missing = _run([str(ROOT / "scripts/ros2run.sh"), "plant_sim_ros", "plant_node", "--ros-args",
                    "--params-file", "nope.yaml"], tmp_path)
    assert missing.returncode == 2 and missing.stderr == "ros2run.sh: no params file nope.yaml\n"
