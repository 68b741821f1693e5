"""Each package is a genuine ament_python package whose package.xml and setup.py agree, and
whose executables sit where `ros2 run` looks for them."""
import configparser
import importlib
import os
import xml.etree.ElementTree as ET
from distutils.core import run_setup  # setuptools' vendored distutils
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["msgs_schema", "plant_sim_ros", "trajectory_ros", "adaptive_control_ros"]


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
    # the project's own packages it depends on are declared
    deps = {d.text for d in manifest.findall("exec_depend")}
    src = "\n".join(p.read_text() for p in (ROOT / pkg / pkg).glob("*.py"))
    for other in PACKAGES:
        if other != pkg and (f"from {other}" in src or f"import {other}" in src):
            assert other in deps, f"{pkg} imports {other} but package.xml does not depend on it"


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
