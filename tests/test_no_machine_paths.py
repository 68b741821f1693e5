"""The repository holds nothing of the machine it was built on: no absolute path of a checkout,
a home or a scratch directory in its docs, configs and READMEs (a topic such as /joint_states is
not a path; the ROS install prefix /opt/ros/<distro> and the kernel's /proc, /dev, /sys are the
same on every machine)."""
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOP_DIRECTORIES = ("work", "home", "root", "Users", "tmp", "mnt", "media", "var", "srv", "data",
                   "opt", "usr", "etc", "private", "scratch", "net", "nix", "workspace", "builds")
"""First components of a file system path (not of a topic or a service name)."""
ALLOWED = ("/opt/ros/", "/tmp/.X11-unix", "/usr/bin/env")
"""The same on every machine: ROS 2's install prefix, X11's socket directory, a shebang's env."""
PATH = re.compile(r"(?<![\w.~/:<>{}$-])/(?:" + "|".join(TOP_DIRECTORIES)
                  + r")(?=/|\b)[^\s)`'\",;]*")
SUFFIXES = (".md", ".yaml", ".yml", ".json", ".xml", ".cfg", ".ini", ".toml", ".txt", ".lock")


def checked_files() -> list[Path]:
    """Tracked docs, configs and READMEs (npm's lock file holds registry URLs only)."""
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split()
    return [ROOT / f for f in tracked
            if (f.endswith(SUFFIXES) or Path(f).name.startswith("README"))
            and not f.endswith("package-lock.json") and (ROOT / f).is_file()]


def machine_paths(text: str) -> list[str]:
    return [m.group(0) for m in PATH.finditer(text) if not m.group(0).startswith(ALLOWED)]


def test_the_pattern_finds_paths_and_leaves_topics():
    text = ("cd /srv/checkout && ls /home/me/x; seeds in `/srv/shared/seeds/`; /tmp/before;\n"
            "topics /joint_states, /controller/state; https://example.org/home/x; "
            "source /opt/ros/jazzy/setup.bash; /proc/net/dev; src/home/x")
    assert machine_paths(text) == ["/srv/checkout", "/home/me/x", "/srv/shared/seeds/",
                                   "/tmp/before"]


def test_no_doc_config_or_readme_names_a_path_of_the_build_machine():
    files = checked_files()
    assert len(files) > 50 and ROOT / "README.md" in files
    found = {str(f.relative_to(ROOT)): paths for f in files
             if (paths := machine_paths(f.read_text(errors="replace")))}
    assert found == {}
