"""The robot models: one MJCF file per robot, simulated by MuJoCo and read by Pinocchio."""
from __future__ import annotations

from pathlib import Path

MODEL_DIR = Path(__file__).resolve().parent / "models"
MODEL_NAMES = ("arm3", "tr_robot", "xy_table", "xy_table_flexible")
NO_EFFORT_LIMIT = 1e9
"""The effort limit of an actuator without ctrlrange (none in practice): plant_node's default and
the controller's anti-windup bound."""


def model_path(name_or_path: str | Path) -> Path:
    """Path of a model given by name (``"tr_robot"``) or by a path to any MJCF file."""
    text = str(name_or_path)
    if text in MODEL_NAMES:
        return MODEL_DIR / f"{text}.xml"
    path = Path(text).expanduser()
    if path.suffix == ".xml" and path.is_file():
        return path.resolve()
    raise FileNotFoundError(
        f"model {text!r} is neither one of {', '.join(MODEL_NAMES)} nor an existing MJCF file"
    )


def model_error(name_or_path: str) -> str | None:
    """Why ``name_or_path`` names no model, or None: the check of every node's ``model``."""
    try:
        model_path(name_or_path)
    except FileNotFoundError as err:
        return str(err)
    return None
