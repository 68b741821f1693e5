"""docs/parameters.md is what scripts/docs/parameters.py makes of the laws' gains dataclasses
now: a gain added, renamed or re-described without regenerating the page fails here."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts" / "docs"))
import parameters  # noqa: E402

from adaptive_control_ros.build import LAWS  # noqa: E402


def test_the_page_is_current():
    assert (ROOT / "docs" / "parameters.md").read_text() == parameters.page(), \
        "docs/parameters.md is not current: run python scripts/docs/parameters.py"


def test_every_law_and_every_gain_has_its_row():
    text = parameters.page()
    for name, (_, gains_type) in LAWS.items():
        section = text.split(f"## `{name}`\n", 1)[1].split("\n## ", 1)[0]
        rows = [line for line in section.splitlines() if line.startswith("| `")]
        assert [row.split("`")[1] for row in rows] == list(gains_type.__dataclass_fields__), name
    assert "| `parameterisation` | string | `base` | one of `base`, `seed` | yes |" in text
    assert ("| `K` | double_array (one per joint, or one for all) | `[0.1]` | [0, 1e+06] |  |"
            in text)


def test_the_check_mode_fails_on_a_stale_page(tmp_path, monkeypatch):
    stale = tmp_path / "parameters.md"
    stale.write_text(parameters.page().replace("| `kd` |", "| `kd_old` |", 1))
    monkeypatch.setattr(parameters, "DOC", stale)
    monkeypatch.setattr(parameters, "ROOT", tmp_path)
    monkeypatch.setattr(sys, "argv", ["parameters.py", "--check"])
    try:
        parameters.main()
    except SystemExit as stop:
        assert "parameters.md is not current" in str(stop.code)
    else:
        raise AssertionError("--check passed a stale page")
    run = subprocess.run([sys.executable, "scripts/docs/parameters.py", "--check"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
