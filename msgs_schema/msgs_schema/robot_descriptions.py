"""Robot descriptions: a ``model`` name or path resolved to the one file MuJoCo and Pinocchio read.

Why here: every node names its robot by the same ``model`` parameter, and the controller, the
observer, the trajectory node and the watching tools need the file without the simulator
(plant_sim_ros), as a controller of a real arm would. msgs_schema is the package all of them
already depend on; it imports neither MuJoCo nor Pinocchio at load time.

A description is either
- one of the seeds' MJCF files shipped here (``arm3``, ``tr_robot``, ``xy_table``,
  ``xy_table_flexible``, in ``robots/``), or any MJCF path (``.xml``);
- a URDF: ``ur5`` and ``panda`` from the pinned ``example-robot-data`` package
  (``ur_description/urdf/ur5_robot.urdf``, ``panda_description/urdf/panda.urdf``), or any URDF
  path (``.urdf``). ``package://PKG/...`` paths are looked up in the share folders of
  example-robot-data and of ``AMENT_PREFIX_PATH`` (a sourced ROS workspace), then relative to
  the URDF's folder.

Joints that no law drives are *locked*: removed from the simulated and the controlled model
alike (welded at a fixed position; Pinocchio's ``buildReducedModel``) and still published in
``/joint_states`` at that position, as a driver publishes a gripper it does not move.
``panda`` locks its two finger joints at 0 (closed). A robot file (``.yaml``: the description,
its locked joints and its tool frame, ``_from_robot_file``) does the same for one's own URDF,
so that every node, given the same ``model``, reads the same robot.

What a URDF must satisfy to be taken (``urdf_problems``; refused with the reason otherwise):
a fixed-base tree of revolute and prismatic joints (``floating`` and ``planar`` joints, and
``continuous`` ones, whose Pinocchio model has two coordinates, are refused); every link a
moving joint carries has an ``<inertial>`` with a positive mass; every mesh file exists.
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Mapping, Optional

ROBOTS_DIR = Path(__file__).resolve().parent / "robots"
MJCF_ROBOTS = ("arm3", "tr_robot", "xy_table", "xy_table_flexible")
URDF_ROBOTS = {
    "ur5": ("example-robot-data", "robots/ur_description/urdf/ur5_robot.urdf", {}, "tool0"),
    "panda": ("example-robot-data", "robots/panda_description/urdf/panda.urdf",
              {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}, "panda_hand_tcp"),
}
"""name: (distribution, file in its share folder, joints locked at a position, tool frame)."""
ROBOT_NAMES = MJCF_ROBOTS + tuple(URDF_ROBOTS)
MODEL_HELP = (f"robot: {', '.join(ROBOT_NAMES)}, or a path to an MJCF (.xml), URDF (.urdf) or "
              "robot (.yaml) file (docs/your_robot.md); every node of a run takes the same")
"""The description of every node's ``model`` parameter."""
NO_EFFORT_LIMIT = 1e9
"""The effort limit of an actuator without ctrlrange (none in practice): plant_node's default and
the controller's anti-windup bound."""
URDF_JOINTS = ("revolute", "prismatic", "fixed")
MESH_SUFFIXES = (".stl", ".obj", ".msh")
"""The mesh formats MuJoCo reads (a DAE visual is replaced by a same-named one of these)."""


class DescriptionError(ValueError):
    """A model name or file that cannot be used, with the reason."""


@dataclass(frozen=True)
class RobotDescription:
    """One robot: its file, its format and the joints held at a fixed position (hashable: the
    regressor's structure is cached per description)."""

    name: str
    path: Path
    locked_items: tuple[tuple[str, float], ...] = ()
    tool_frame: str = ""
    """The body a payload attaches to ('': the model's last body)."""

    @property
    def locked(self) -> dict[str, float]:
        """joint -> the position it is locked at, in the description's order."""
        return dict(self.locked_items)

    @property
    def format(self) -> str:
        return "urdf" if self.path.suffix.lower() == ".urdf" else "mjcf"


def _share_dir(distribution: str) -> Path:
    """``share/<distribution>`` of a cmeel wheel (example-robot-data installs there)."""
    try:
        dist = metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        raise DescriptionError(
            f"the robot descriptions of {distribution!r} are not installed (scripts/setup.sh "
            "installs the pinned version of requirements.lock)") from None
    return Path(str(dist.locate_file(f"cmeel.prefix/share/{distribution}")))


def describe(name_or_path: str | Path, locked_joints: Optional[Mapping[str, float]] = None
             ) -> RobotDescription:
    """The description named ``name_or_path`` (one of ``ROBOT_NAMES``, or an MJCF ``.xml`` or
    URDF ``.urdf`` path); ``locked_joints`` adds joints held at the given positions."""
    text = str(name_or_path)
    extra = {name: float(position) for name, position in (locked_joints or {}).items()}
    if text in MJCF_ROBOTS:
        return RobotDescription(text, ROBOTS_DIR / f"{text}.xml", tuple(extra.items()))
    if text in URDF_ROBOTS:
        distribution, relative, locked, tool = URDF_ROBOTS[text]
        return RobotDescription(text, _share_dir(distribution) / relative,
                                tuple({**locked, **extra}.items()), tool)
    path = Path(text).expanduser()
    if path.suffix.lower() in (".xml", ".urdf") and path.is_file():
        return RobotDescription(path.stem, path.resolve(), tuple(extra.items()))
    if path.suffix.lower() in (".yaml", ".yml") and path.is_file():
        return _from_robot_file(path, extra)
    raise DescriptionError(
        f"model {text!r} is neither one of {', '.join(ROBOT_NAMES)} nor an existing MJCF (.xml), "
        "URDF (.urdf) or robot (.yaml) file")


ROBOT_FILE_KEYS = ("description", "locked_joints", "tool_frame")


def _from_robot_file(path: Path, extra: Mapping[str, float]) -> RobotDescription:
    """A robot file: YAML naming the description (a path relative to the file, or a name of
    ``ROBOT_NAMES``), the joints it locks (``{joint: position}``) and its tool frame::

        description: my_arm.urdf
        locked_joints: {gripper_left: 0.0, gripper_right: 0.0}
        tool_frame: flange
    """
    import yaml

    try:
        content = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise DescriptionError(f"{path.name}: not YAML ({err})") from None
    if not isinstance(content, dict) or "description" not in content:
        raise DescriptionError(f"{path.name}: a robot file needs 'description: FILE.urdf' (keys: "
                               f"{', '.join(ROBOT_FILE_KEYS)})")
    unknown = sorted(set(content) - set(ROBOT_FILE_KEYS))
    if unknown:
        raise DescriptionError(f"{path.name}: unknown key {', '.join(unknown)} (keys: "
                               f"{', '.join(ROBOT_FILE_KEYS)})")
    target = str(content["description"])
    inner = target if target in ROBOT_NAMES else str((path.parent / target).resolve())
    if inner.endswith((".yaml", ".yml")):
        raise DescriptionError(f"{path.name}: its description must be an MJCF or URDF file")
    locked = content.get("locked_joints") or {}
    if not isinstance(locked, dict) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in locked.values()):
        raise DescriptionError(f"{path.name}: locked_joints must map joint names to positions")
    base = describe(inner, {**locked, **extra})
    return RobotDescription(path.stem, base.path, base.locked_items,
                            str(content.get("tool_frame", base.tool_frame)))


def model_path(name_or_path: str | Path) -> Path:
    """The file of a model given by name or path."""
    return describe(name_or_path).path


def model_error(name_or_path: str) -> Optional[str]:
    """Why ``name_or_path`` names no usable model, or None: the check of every node's ``model``
    (a URDF is read here too, so that a broken one is refused before anything starts)."""
    try:
        description = describe(name_or_path)
        if description.format == "urdf":
            problems = urdf_problems(description)
            if problems:
                return f"{description.path.name}: " + "; ".join(problems)
    except DescriptionError as err:
        return str(err)
    return None


# --------------------------------------------------------------------------------------------
# URDF: checks and the text MuJoCo compiles
# --------------------------------------------------------------------------------------------
def _package_roots() -> list[Path]:
    roots = []
    for distribution in {entry[0] for entry in URDF_ROBOTS.values()}:
        try:
            roots.append(_share_dir(distribution).parent)
        except DescriptionError:
            pass
    roots += [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return roots


def resolve_mesh(filename: str, urdf_dir: Path) -> Optional[Path]:
    """The file a URDF ``<mesh filename>`` names: ``package://PKG/rest`` in the share folders
    (``_package_roots``), ``file://`` and plain paths relative to the URDF's folder."""
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://"):].partition("/")
        candidates = [root / package / rest for root in _package_roots()]
    else:
        plain = filename[len("file://"):] if filename.startswith("file://") else filename
        candidates = [urdf_dir / plain]
    return next((c.resolve() for c in candidates if c.is_file()), None)


def _mujoco_mesh(mesh: Path) -> Optional[Path]:
    """``mesh`` if MuJoCo reads its format, else a same-named STL/OBJ beside it or in a sibling
    ``collision`` folder (the DAE visual meshes of example-robot-data have STL twins there)."""
    if mesh.suffix.lower() in MESH_SUFFIXES:
        return mesh
    for folder in (mesh.parent, mesh.parent.parent / "collision"):
        for suffix in MESH_SUFFIXES:
            candidate = folder / (mesh.stem + suffix)
            if candidate.is_file():
                return candidate
    return None


def _moving_links(root: ET.Element) -> dict[str, str]:
    """child link -> joint name for every joint that moves."""
    return {j.find("child").get("link"): j.get("name") for j in root.findall("joint")
            if j.get("type") != "fixed" and j.find("child") is not None}


def urdf_problems(description: RobotDescription) -> list[str]:
    """Why MuJoCo's plant or the laws cannot take this URDF (empty: usable)."""
    try:
        root = ET.parse(description.path).getroot()
    except ET.ParseError as err:
        return [f"not well-formed XML ({err})"]
    problems = []
    names = set()
    for joint in root.findall("joint"):
        kind, name = joint.get("type"), joint.get("name")
        names.add(name)
        if kind not in URDF_JOINTS:
            problems.append(
                f"joint {name!r} is {kind}: the laws take fixed-base chains of revolute and "
                "prismatic joints (declare a continuous joint revolute with limits)")
    links = {link.get("name"): link for link in root.findall("link")}
    for link_name, joint in _moving_links(root).items():
        inertial = links.get(link_name, ET.Element("link")).find("inertial")
        mass = inertial.find("mass") if inertial is not None else None
        if mass is None or float(mass.get("value", "0")) <= 0:
            problems.append(f"link {link_name!r}, moved by joint {joint!r}, has no <inertial> "
                            "with a positive mass")
    for name in description.locked:
        if name not in names:
            problems.append(f"locked joint {name!r} is not a joint of this URDF")
    for link in links.values():
        for mesh in link.iter("mesh"):
            filename = mesh.get("filename", "")
            if resolve_mesh(filename, description.path.parent) is None:
                problems.append(f"mesh {filename!r} of link {link.get('name')!r} not found")
    return problems


def mujoco_urdf_text(description: RobotDescription) -> tuple[str, list[str]]:
    """The URDF text MuJoCo compiles, and notes of what was changed: mesh paths resolved to
    files, a visual mesh MuJoCo cannot read (DAE) replaced by its STL twin or left out, and
    MuJoCo's compiler told to keep visual geoms, the bodies of fixed joints (the tool frame) and
    the URDF's inertias as written (``balanceinertia`` off, no inertia from geoms)."""
    problems = urdf_problems(description)
    if problems:
        raise DescriptionError(f"{description.path.name}: " + "; ".join(problems))
    root = ET.parse(description.path).getroot()
    notes = []
    for link in root.findall("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            found = _mujoco_mesh(resolve_mesh(mesh.get("filename"), description.path.parent))
            if found is None:
                link.remove(visual)
                notes.append(f"visual mesh {mesh.get('filename')} left out (no STL/OBJ twin)")
            else:
                mesh.set("filename", str(found))
        for collision in link.findall("collision"):
            mesh = collision.find("geometry/mesh")
            if mesh is not None:
                mesh.set("filename", str(resolve_mesh(mesh.get("filename"), description.path.parent)))
    for old in root.findall("mujoco"):
        root.remove(old)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", strippath="false", discardvisual="false",
                  balanceinertia="false", fusestatic="false", inertiafromgeom="false",
                  angle="radian")
    return ET.tostring(root, encoding="unicode"), notes


def urdf_effort_limits(description: RobotDescription) -> dict[str, float]:
    """joint -> the URDF's ``<limit effort>`` (joints without one are left out)."""
    root = ET.parse(description.path).getroot()
    limits = {}
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is not None and float(limit.get("effort", "0")) > 0:
            limits[joint.get("name")] = float(limit.get("effort"))
    return limits
