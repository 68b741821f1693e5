"""Each package is a genuine ament_python package whose package.xml and setup.py agree, whose
executables sit where `ros2 run` looks for them, and whose every import (of every module, at
any depth: a function's lazy import too) is declared: in package.xml (a rosdep key, or named in
its "no rosdep key" comment) and in requirements.txt, whose names the lock pins."""
import ast
import configparser
import importlib
import os
import re
import sys
import xml.etree.ElementTree as ET
from distutils.core import run_setup  # setuptools' vendored distutils
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["msgs_schema", "plant_sim_ros", "trajectory_ros", "adaptive_control_ros"]

DEPENDENCIES = {
    # import name: (its package.xml key, None where Jazzy has no rosdep key; requirements.txt)
    "rclpy": ("rclpy", "ros-jazzy-rclpy"),
    "std_msgs": ("std_msgs", "ros-jazzy-common-interfaces"),
    "sensor_msgs": ("sensor_msgs", "ros-jazzy-common-interfaces"),
    "std_srvs": ("std_srvs", "ros-jazzy-std-srvs"),
    "rosgraph_msgs": ("rosgraph_msgs", "ros-jazzy-rosgraph-msgs"),
    "rcl_interfaces": ("rcl_interfaces", "ros-jazzy-rcl-interfaces"),
    "builtin_interfaces": ("builtin_interfaces", "ros-builtin-interfaces"),
    "ament_index_python": ("ament_index_python", "ros-ament-index-python"),
    "numpy": ("python3-numpy", "numpy"),
    "scipy": ("python3-scipy", "scipy"),
    "numba": ("python3-numba", "numba"),
    "pinocchio": ("pinocchio", "pin"),  # ros-jazzy-pinocchio
    "eigenpy": ("eigenpy", "eigenpy"),
    "mujoco": ("python3-mujoco-pip", "mujoco"),
    "rosbags": ("python3-rosbags-pip", "rosbags"),
    "mcap": (None, "mcap"),
    "matplotlib": ("python3-matplotlib", "matplotlib"),
    "PIL": ("python3-pil", "pillow"),
    "imageio_ffmpeg": (None, "imageio-ffmpeg"),
    "yaml": ("python3-yaml", "pyyaml"),
    "foxglove": (None, "foxglove-sdk"),
    "foxglove_websocket": (None, "foxglove-websocket"),
    "websockets": ("python3-websockets", "websockets"),
    "dask": (None, "dask"),
    "distributed": (None, "distributed"),
    "optuna": (None, "optuna"),
    "tqdm": ("python3-tqdm", "tqdm"),
    "pytest": ("python3-pytest", "pytest"),
    "psutil": ("python3-psutil", "psutil"),
}
NOT_IMPORTED = {  # requirements.txt names no module imports, and why they are direct
    "example-robot-data": "the robot descriptions read from its share directory",
    "pytest-xdist": "scripts/test.sh runs test files in parallel (-n)",
    "colcon-common-extensions": "colcon build of the packages",
    "py-spy": "the benchmarks' profiles",
}
NO_ROSDEP_KEY = "no rosdep key in Jazzy"


def imports_of(path: Path) -> set[str]:
    """Top-level names of every absolute import in a module, at any depth of its code."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


SCRIPT_MODULES = {p.stem for top in ("tests", "scripts", "examples")
                  for p in (ROOT / top).rglob("*.py")}
"""The repository's own script modules (helpers imported with their folder on sys.path)."""


def external_imports(paths) -> dict[str, list[str]]:
    """Import name -> the files importing it, for imports of neither the standard library, the
    project's packages nor the repository's script modules."""
    found: dict[str, list[str]] = {}
    for path in paths:
        outside = imports_of(path) - set(sys.stdlib_module_names) - set(PACKAGES)
        for name in outside - SCRIPT_MODULES:
            found.setdefault(name, []).append(str(path.relative_to(ROOT)))
    return found


def manifest(pkg):
    return ET.parse(ROOT / pkg / "package.xml",
                    ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()


def declared(pkg, kinds=("exec_depend",)) -> set[str]:
    """package.xml keys of ``kinds``, and the names its "no rosdep key" comment lists."""
    root = manifest(pkg)
    keys = {d.text for kind in kinds for d in root.findall(kind)}
    for comment in root.iter(ET.Comment):
        if NO_ROSDEP_KEY in comment.text:
            keys |= set(comment.text.split(":", 1)[1].split())
    return keys


def key_of(name: str) -> str:
    """What package.xml declares for an import: its rosdep key, or its PyPI name."""
    key, requirement = DEPENDENCIES[name]
    return key or requirement


def requirement_names(text: str) -> list[str]:
    names = []
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if line:
            names.append(re.split(r"[\[=<>~!; ]", line)[0])
    return names


def normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def setup_of(pkg):
    cwd = os.getcwd()
    os.chdir(ROOT / pkg)
    try:
        return run_setup("setup.py", stop_after="init")
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_and_setup_py_agree(pkg):
    manifest = ET.parse(ROOT / pkg / "package.xml").getroot()
    assert manifest.get("format") == "3"
    assert manifest.findtext("export/build_type") == "ament_python"
    dist = setup_of(pkg)
    assert dist.get_name() == manifest.findtext("name") == pkg
    assert dist.get_version() == manifest.findtext("version")
    assert dist.get_description() == manifest.findtext("description")
    assert dist.get_license() == manifest.findtext("license")
    assert dist.extras_require == {"test": ["pytest"]}  # colcon test's pytest step, not unittest's
    data = {dest: files for dest, files in dist.data_files}
    assert data["share/ament_index/resource_index/packages"] == [f"resource/{pkg}"]
    assert (ROOT / pkg / "resource" / pkg).is_file()
    assert "package.xml" in data[f"share/{pkg}"]
    configs = sorted(str(p.relative_to(ROOT / pkg)) for p in (ROOT / pkg / "config").glob("*.yaml"))
    configs = sorted(configs + [str(p.relative_to(ROOT / pkg))  # Foxglove layouts, DDS profile
                                for ext in ("json", "xml")
                                for p in (ROOT / pkg / "config").glob(f"*.{ext}")])
    assert sorted(data.get(f"share/{pkg}/config", [])) == configs
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / pkg / "setup.cfg")
    assert cfg["develop"]["script_dir"] == f"$base/lib/{pkg}"
    assert cfg["install"]["install_scripts"] == f"$base/lib/{pkg}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_import_of_every_module_is_an_exec_depend(pkg):
    """The project's packages it imports and every other import, in a module at any depth."""
    modules = sorted((ROOT / pkg / pkg).rglob("*.py"))
    deps = declared(pkg)
    for other in PACKAGES:
        users = [str(m.relative_to(ROOT)) for m in modules if other in imports_of(m)]
        if other != pkg and users:
            assert other in deps, f"{pkg} imports {other} ({users[0]}) but package.xml lacks it"
    for name, users in sorted(external_imports(modules).items()):
        assert name in DEPENDENCIES, f"{users[0]} imports {name}: add it to DEPENDENCIES here, " \
                                     "package.xml and requirements.txt"
        assert key_of(name) in deps, f"{users[0]} imports {name}: {pkg}/package.xml has no " \
                                     f"<exec_depend>{key_of(name)}</exec_depend>"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_import_of_a_package_test_is_declared_by_it_or_its_dependencies(pkg):
    """rosdep installs a package's test_depends and, transitively, its dependencies'
    exec_depends."""
    deps, todo, seen = set(), [pkg], set()
    while todo:
        current = todo.pop()
        seen.add(current)
        kinds = ("exec_depend", "test_depend") if current == pkg else ("exec_depend",)
        keys = declared(current, kinds)
        deps |= keys
        todo += [k for k in keys if k in PACKAGES and k not in seen]
    tests = sorted((ROOT / pkg / "test").glob("*.py"))
    for name, users in sorted(external_imports(tests).items()):
        assert name in DEPENDENCIES, f"{users[0]} imports {name}: add it to DEPENDENCIES here"
        assert key_of(name) in deps, f"{users[0]} imports {name}: {pkg}/package.xml has no " \
                                     f"<test_depend>{key_of(name)}</test_depend>"


def test_requirements_txt_is_every_import_and_the_lock_pins_each():
    """requirements.txt names the direct dependencies of the packages, tests and scripts (and
    nothing else), each pinned in requirements.lock with ==."""
    required = {normal(n) for n in requirement_names((ROOT / "requirements.txt").read_text())}
    pinned = {normal(line.split("==")[0]) for line in
              (ROOT / "requirements.lock").read_text().splitlines() if "==" in line}
    code = [p for top in [*PACKAGES, "tests", "scripts", "examples"]
            for p in sorted((ROOT / top).rglob("*.py"))
            if p.name != "setup.py"]  # setuptools: what colcon and pip build with
    imported = external_imports(code)
    for name, users in sorted(imported.items()):
        assert name in DEPENDENCIES, f"{users[0]} imports {name}: add it to DEPENDENCIES here"
        assert normal(DEPENDENCIES[name][1]) in required, \
            f"{users[0]} imports {name}: requirements.txt lacks {DEPENDENCIES[name][1]}"
    used = {normal(DEPENDENCIES[name][1]) for name in imported} | set(map(normal, NOT_IMPORTED))
    assert required - used == set(), "requirements.txt names what nothing imports"
    assert required - pinned == set(), "requirements.lock does not pin these"


def test_every_key_without_a_rosdep_key_is_said_so():
    """An import whose package.xml key is None is named in the package's comment, never as an
    exec_depend rosdep would fail to resolve."""
    for pkg in PACKAGES:
        exec_depends = {d.text for d in manifest(pkg).findall("exec_depend")}
        for name, (key, requirement) in DEPENDENCIES.items():
            if key is None:
                assert requirement not in exec_depends, f"{pkg}: {requirement} has no rosdep key"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_entry_points_exist_and_are_installed_where_ros2_run_looks(pkg):
    dist = setup_of(pkg)
    for spec in dist.entry_points.get("console_scripts", []):
        name, target = (s.strip() for s in spec.split("="))
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), spec
        exe = Path(get_package_prefix(pkg)) / "lib" / pkg / name
        assert exe.is_file() and os.access(exe, os.X_OK), exe
    assert (Path(get_package_share_directory(pkg)) / "package.xml").is_file()


def test_models_are_installed_as_package_data():
    share = Path(get_package_share_directory("msgs_schema")) / "robots"
    assert sorted(p.name for p in share.glob("*.xml")) == sorted(
        p.name for p in (ROOT / "msgs_schema" / "msgs_schema" / "robots").glob("*.xml"))


def test_the_readme_recipe_installs_every_dependency_rosdep_cannot():
    """The README's Jazzy recipe pip-installs, at the lock's pins, exactly what has no rosdep
    key or only a pip key (refused by Ubuntu 24.04's system pip), and what no module imports."""
    readme = (ROOT / "README.md").read_text()
    (names,) = re.findall(r"grep -E '\^\(([^)]*)\)==' ", readme)
    keyless = {requirement for key, requirement in DEPENDENCIES.values()
               if key is None or key.endswith("-pip")}
    assert set(names.split("|")) == keyless | {"example-robot-data"}
    skipped = re.findall(r'--skip-keys "([^"]*)"', readme)
    assert skipped == [" ".join(sorted(key for key, _ in DEPENDENCIES.values()
                                       if key and key.endswith("-pip")))]
