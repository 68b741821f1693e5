"""scripts/env.sh's middleware settings: the Fast DDS profile it names (msgs_schema/config/
fastdds_discovery.xml) is the one a fresh shell gets, Fast DDS loads it without an error, and it
announces participants more often than Fast DDS's 3 s."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROFILE = ROOT / "msgs_schema" / "config" / "fastdds_discovery.xml"
FASTDDS_ANNOUNCEMENT_DEFAULT_S = 3.0
NS = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def start_a_node(profile: Path) -> subprocess.CompletedProcess:
    """A process that creates an rclpy node with ``profile`` as Fast DDS's default profile file."""
    env = {**os.environ, "FASTRTPS_DEFAULT_PROFILES_FILE": str(profile)}
    code = "import rclpy; rclpy.init(); rclpy.create_node('profile_probe'); print('node up')"
    # Fast DDS logs its XML parser's errors to stdout
    return subprocess.run([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=120)


def test_env_sh_names_the_profile_unless_the_user_has_one():
    def profile_after_env_sh(preset: str | None) -> str:
        env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
        if preset is not None:
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = preset
        return subprocess.run(
            ["bash", "-c", 'source scripts/env.sh && printf %s "$FASTRTPS_DEFAULT_PROFILES_FILE"'],
            cwd=ROOT, env=env, capture_output=True, text=True, check=True).stdout

    assert Path(profile_after_env_sh(None)) == PROFILE
    assert profile_after_env_sh("/home/me/my_profile.xml") == "/home/me/my_profile.xml"


def test_profile_announces_participants_more_often_than_fastdds_default():
    lease = ET.parse(PROFILE).getroot().find(
        "dds:profiles/dds:participant[@is_default_profile='true']/dds:rtps/dds:builtin/"
        "dds:discovery_config/dds:leaseAnnouncement", NS)
    period = float(lease.findtext("dds:sec", namespaces=NS)) + 1e-9 * float(
        lease.findtext("dds:nanosec", namespaces=NS))
    assert period == 0.5 < FASTDDS_ANNOUNCEMENT_DEFAULT_S


@pytest.mark.ros
def test_fastdds_loads_the_profile_without_an_error(tmp_path):
    loaded = start_a_node(PROFILE)
    assert loaded.returncode == 0 and "node up" in loaded.stdout, loaded.stdout
    assert "XMLPARSER" not in loaded.stdout, loaded.stdout
    # the check sees a profile Fast DDS refuses
    broken = tmp_path / "broken.xml"
    broken.write_text(PROFILE.read_text().replace("<sec>0</sec>", "<sec>half</sec>"))
    refused = start_a_node(broken)
    assert "XMLPARSER" in refused.stdout and "Error parsing" in refused.stdout
