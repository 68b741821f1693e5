"""A robot's URDF with wrong inertials: the controller's model of a user whose URDF is off.

Each link with an ``<inertial>`` gets one factor ``f`` drawn uniformly from [low, high] (numpy
``default_rng(seed)``, in the file's link order): its mass and its inertia tensor are multiplied
by ``f``, its centre of mass is kept (the same shape at another density, so the link stays a
physical body). The kinematics are the original's: the same joints, origins, axes and limits,
and the meshes referenced as in the original (``package://`` kept; a relative path, which the
copy's folder would not resolve, written as the file it named).

Joints the description locks (``RobotDescription.locked``: Panda's fingers) become ``fixed``
joints at their locked position, so that the copy, read from its path, is the 7-joint model the
plant simulates and the controller drives (a path carries no locked joints of its own).

usage: python -m adaptive_control_ros.model.perturb MODEL OUT.urdf [--seed S] [--low L] [--high H]
prints each link's factor.
"""
from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from msgs_schema.robot_descriptions import RobotDescription, describe, resolve_mesh

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def link_factors(links: list[str], seed: int, low: float = 0.5, high: float = 1.5) -> dict[str, float]:
    """link -> factor, uniform in [low, high] from ``default_rng(seed)`` in the order given."""
    if not (np.isfinite(low) and np.isfinite(high)) or low <= 0 or high < low:
        raise ValueError(f"scale range [{low}, {high}]: 0 < low <= high expected")
    values = np.random.default_rng(seed).uniform(low, high, len(links))
    return {link: float(f) for link, f in zip(links, values)}


def _fixed_origin(joint: ET.Element, position: float) -> tuple[str, str]:
    """The origin (xyz, rpy) of ``joint`` held at ``position``: T_origin T_joint(position)."""
    import pinocchio as pin  # here: the factors need no Pinocchio

    origin = joint.find("origin")
    xyz = np.array((origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split(), float)
    rpy = np.array((origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split(), float)
    axis_element = joint.find("axis")
    axis = np.array((axis_element.get("xyz") if axis_element is not None else "1 0 0").split(), float)
    axis /= np.linalg.norm(axis)
    R = pin.rpy.rpyToMatrix(*rpy)
    if joint.get("type") == "prismatic":
        xyz = xyz + R @ (axis * position)
    else:
        R = R @ pin.AngleAxis(position, axis).matrix()
    return " ".join(f"{v:.17g}" for v in xyz), " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(R))


def scaled_urdf_text(description: RobotDescription, factors: dict[str, float]) -> str:
    """The URDF of ``description`` with each link in ``factors`` scaled, locked joints fixed
    and relative mesh paths resolved (module docstring)."""
    if description.format != "urdf":
        raise ValueError(f"{description.path.name}: a URDF expected (the wrong-inertials copy is "
                         "written for URDF robots)")
    root = ET.parse(description.path).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    unknown = sorted(set(factors) - set(links))
    if unknown:
        raise ValueError(f"{description.path.name}: no link {', '.join(unknown)}")
    for name, f in factors.items():
        inertial = links[name].find("inertial")
        if inertial is None:
            raise ValueError(f"link {name!r} has no <inertial> to scale")
        mass = inertial.find("mass")
        mass.set("value", f"{float(mass.get('value')) * f:.17g}")
        inertia = inertial.find("inertia")
        for key in INERTIA_KEYS:
            inertia.set(key, f"{float(inertia.get(key, '0')) * f:.17g}")
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    for name, position in description.locked.items():
        joint = joints[name]
        xyz, rpy = _fixed_origin(joint, position)
        for child in list(joint):
            if child.tag not in ("parent", "child"):
                joint.remove(child)
        ET.SubElement(joint, "origin", xyz=xyz, rpy=rpy)
        joint.set("type", "fixed")
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        if not filename.startswith("package://"):
            found = resolve_mesh(filename, description.path.parent)
            if found is not None:
                mesh.set("filename", str(found))
    return ET.tostring(root, encoding="unicode")


def write_scaled_urdf(model: str, out: Path, seed: int, low: float = 0.5, high: float = 1.5
                      ) -> dict[str, float]:
    """Writes ``model``'s URDF with every inertial link scaled (``link_factors``) to ``out``;
    returns the factors."""
    description = describe(model)
    if description.format != "urdf":
        raise ValueError(f"model {model!r} is not a URDF robot")
    root = ET.parse(description.path).getroot()
    names = [link.get("name") for link in root.findall("link") if link.find("inertial") is not None]
    factors = link_factors(names, seed, low, high)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(scaled_urdf_text(description, factors))
    return factors


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", help="a URDF robot: ur5, panda or a .urdf path")
    parser.add_argument("out", type=Path, help="the URDF to write")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--low", type=float, default=0.5)
    parser.add_argument("--high", type=float, default=1.5)
    args = parser.parse_args(argv)
    try:
        factors = write_scaled_urdf(args.model, args.out, args.seed, args.low, args.high)
    except ValueError as err:
        print(f"perturb: {err}", file=sys.stderr)
        return 2
    for link, f in factors.items():
        print(f"{link} {f:.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
