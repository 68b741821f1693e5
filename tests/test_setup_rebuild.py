"""A second scripts/setup.sh run rebuilds nothing: what decides a colcon build or a kernel
compile (``setup.sh --hashes``) does not change when the kernels' numba cache appears in the
packages' __pycache__ folders, as it does after the first run on a fresh clone."""
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["msgs_schema", "plant_sim_ros", "trajectory_ros", "adaptive_control_ros"]

pytestmark = pytest.mark.processes


def _clone(tmp: Path) -> Path:
    """The files setup.sh hashes, as a fresh clone has them (tracked files only)."""
    tracked = subprocess.run(["git", "ls-files", "scripts/setup.sh", "requirements.lock",
                              *PACKAGES], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for name in tracked:
        (tmp / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, tmp / name)
    return tmp


def _hashes(tree: Path) -> dict:
    out = subprocess.run(["bash", str(tree / "scripts/setup.sh"), "--hashes"], cwd=tree,
                         capture_output=True, text=True, check=True).stdout
    return dict(line.split() for line in out.splitlines())


def test_compiled_kernels_change_no_hash(tmp_path):
    tree = _clone(tmp_path)
    first = _hashes(tree)
    assert set(first) == {"build", "kernels"}
    # what the first run leaves: numba's cache (index and data) and bytecode in __pycache__
    for pkg in PACKAGES:
        for folder in (tree / pkg / pkg, tree / pkg / pkg / "models"):
            if folder.is_dir():
                cache = folder / "__pycache__"
                cache.mkdir(exist_ok=True)
                (cache / "kernels.step-12.py311.nbi").write_bytes(b"index")
                (cache / "kernels.step-12.py311.1.nbc").write_bytes(b"code")
                (cache / "kernels.cpython-311.pyc").write_bytes(b"pyc")
    assert _hashes(tree) == first


def test_a_new_module_or_entry_point_rebuilds(tmp_path):
    """The hash still sees what colcon installs: a new module and a changed setup.py."""
    tree = _clone(tmp_path)
    first = _hashes(tree)["build"]
    (tree / "adaptive_control_ros/adaptive_control_ros/new_tool.py").write_text("")
    second = _hashes(tree)["build"]
    assert second != first
    setup_py = tree / "adaptive_control_ros/setup.py"
    setup_py.write_text(setup_py.read_text().replace(
        '"console_scripts": [', '"console_scripts": [\n            "x = y:main",'))
    assert _hashes(tree)["build"] != second
