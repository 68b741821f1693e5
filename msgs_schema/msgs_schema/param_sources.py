"""Where each parameter override of a node comes from, read from its ROS arguments (no rclpy).

rclpy merges a node's ``-p`` overrides and the sections of its ``--params-file`` files that
match the node into one mapping and keeps no provenance; ``sources(args, fqn)`` reads the same
arguments again and says, per parameter name, where it was given and whether it was meant for
this node alone:

- ``-p NAME:=VALUE`` (or ``-p NODE:NAME:=VALUE`` naming this node) and a params-file section
  naming this node (``controller:``, ``/controller:``, ``/ns/controller:`` or nested
  ``ns: controller:``) are this node's own: a name it does not declare is a mistake;
- a section with a wildcard (``/**:``, ``/**/controller:``, ``/*:``) may be read by several
  nodes: a name one of them does not declare may be another's.

Sections are matched as rcl matches them: ``**`` any number of name tokens, ``*`` one; a name
without a leading ``/`` is taken from the root namespace. Parameter names nested in a section
are joined by ``.``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional

import yaml


@dataclass(frozen=True)
class Source:
    """One override: ``where`` it was given (for messages) and whether it is ``own``."""

    where: str
    own: bool


def _split(args: Iterable[str]) -> tuple[list[str], list[str]]:
    ros, user, inside = [], [], False
    for arg in args:
        if arg == "--ros-args":
            inside = True
        elif arg == "--" and inside:
            inside = False
        else:
            (ros if inside else user).append(arg)
    return ros, user


def ros_arguments(args: Iterable[str]) -> list[str]:
    """The arguments between each ``--ros-args`` and the next ``--`` (or the end)."""
    return _split(args)[0]


def user_arguments(args: Iterable[str]) -> list[str]:
    """The others (``rclpy.utilities.remove_ros_args`` without rcl, which fails on a missing
    params file before saying which)."""
    return _split(args)[1]


def _pattern(key: str) -> re.Pattern:
    tokens = key.strip("/").split("/")
    parts = []
    for token in tokens:
        if token == "**":
            parts.append(r"(?:/[^/]+)*")
        else:
            parts.append("/" + re.escape(token).replace(r"\*", "[^/]+"))
    return re.compile("".join(parts) + r"\Z")


def _sections(content, prefix: str = "") -> Iterable[tuple[str, dict]]:
    """(node key, its ros__parameters) of a params file, nested namespaces joined by ``/``."""
    if not isinstance(content, dict):
        return
    for key, value in content.items():
        key = f"{prefix}/{str(key).strip('/')}" if prefix else str(key)
        if not isinstance(value, dict):
            continue
        if "ros__parameters" in value:
            yield key, value["ros__parameters"] or {}
        else:
            yield from _sections(value, key)


def _names(parameters, prefix: str = "") -> Iterable[str]:
    for key, value in (parameters or {}).items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            yield from _names(value, name)
        else:
            yield name


def file_sources(path: str, fqn: str) -> dict[str, Source]:
    """The overrides a params file gives the node ``fqn`` (``/ns/name``), by parameter name."""
    content = yaml.safe_load(Path(path).read_text())
    out: dict[str, Source] = {}
    for key, parameters in _sections(content):
        if not _pattern(key).match(fqn):
            continue
        own = "*" not in key
        for name in _names(parameters):
            if own or name not in out:
                out[name] = Source(f"{path}, section {key}", own)
    return out


def sources(args: Iterable[str], fqn: str) -> dict[str, Source]:
    """Parameter name -> ``Source`` of every override in ``args`` (a process's command line)
    that reaches the node ``fqn``; later arguments win, as in rcl, and an own source wins over
    a shared one."""
    out: dict[str, Source] = {}
    node_name = fqn.rsplit("/", 1)[-1]
    ros = ros_arguments(args)
    for flag, value in zip(ros, ros[1:] + [None]):
        found: dict[str, Source] = {}
        if flag in ("-p", "--param") and value and ":=" in value:
            target, _, rule = value.partition(":=")[0].rpartition(":")
            if target in ("", node_name, fqn):
                found[rule] = Source(f"{flag} {value}", True)
        elif flag == "--params-file" and value:
            found = file_sources(value, fqn)
        for name, source in found.items():
            if source.own or not out.get(name, Source("", False)).own:
                out[name] = source
    return out


def missing_params_file(args: Iterable[str]) -> Optional[str]:
    """The first ``--params-file`` among ``args`` that is not a readable file, else None."""
    ros = ros_arguments(args)
    for flag, value in zip(ros, ros[1:] + [None]):
        if flag == "--params-file" and value and not Path(value).is_file():
            return value
    return None
