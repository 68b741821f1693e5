"""container: several of the project's nodes in one process on one executor, as a ROS 2
component container runs components; processes are a deployment choice, the nodes stay nodes.

    container plant_sim_ros/plant_node --ros-args --params-file plant.yaml -p stop_after:=6.0 \\
        -- trajectory_ros/trajectory_node --ros-args --params-file tr_circle.yaml \\
        -- adaptive_control_ros/controller_node --ros-args --params-file tr_composite.yaml

Each ``PACKAGE/EXECUTABLE`` segment (segments are separated by ``--``, which also ends a
``--ros-args`` list) starts that node with exactly its own arguments (rclpy
``Node(cli_args=..., use_global_arguments=False)``): its params files, ``-p`` overrides and
``-r`` remaps, so a ``/**`` section of one node's file does not reach its neighbours. Each node
keeps its name, parameters and services: ``scripts/param.sh``, the recorder and the analysis see
the graph they see with one process per node. Messages between the nodes go through the
middleware (as between processes) unless ``--use-intra-process-comms`` is given, on one
EventsExecutor and one core: a lockstep cycle costs less than across processes. The process
ends when one node finishes (the plant at ``stop_after``, after its readers have acknowledged)
or on SIGINT; a node that refuses its start-up parameters ends it with exit code 2 and the
reason.

``--use-intra-process-comms`` (first, before the nodes; rclcpp's components take it as
``use_intra_process_comms``): the nodes' messages to each other skip the middleware
(msgs_schema.intra_process: each subscription of the container gets its copy of the Python
message, between two executor calls), and go through it only to readers in other processes.
The values are the same as through the middleware; the loop's thread does less per message.
"""
from __future__ import annotations

import importlib
import sys
from functools import partial
from typing import Optional, Sequence

from msgs_schema.runtime import run_nodes

COMPONENTS = {
    "plant_sim_ros/plant_node": "plant_sim_ros.plant_node:PlantNode",
    "trajectory_ros/trajectory_node": "trajectory_ros.trajectory_node:TrajectoryNode",
    "adaptive_control_ros/controller_node": "adaptive_control_ros.nodes.controller_node:ControllerNode",
    "adaptive_control_ros/observer_node": "adaptive_control_ros.nodes.observer_node:ObserverNode",
}
"""The nodes a container runs: ``PACKAGE/EXECUTABLE`` (as ``ros2 run`` names them) -> class."""

INTRA_PROCESS_FLAG = "--use-intra-process-comms"
USAGE = (f"usage: container [{INTRA_PROCESS_FLAG}] PACKAGE/EXECUTABLE [--ros-args ARGS...] "
         "[-- PACKAGE/EXECUTABLE [--ros-args ARGS...]]...\n  nodes: " + ", ".join(COMPONENTS))


def parse_segments(argv: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``[(PACKAGE/EXECUTABLE, its arguments), ...]``; ValueError naming what is wrong."""
    segments, current = [], None
    for arg in argv:
        if arg == "--":
            current = None
        elif current is None:
            if arg not in COMPONENTS:
                raise ValueError(f"{arg!r} is no node a container runs")
            current = (arg, [])
            segments.append(current)
        else:
            current[1].append(arg)
    if not segments:
        raise ValueError("no node given")
    return segments


def node_factory(component: str, cli_args: list[str]):
    module, name = COMPONENTS[component].split(":")
    cls = getattr(importlib.import_module(module), name)
    factory = partial(cls, cli_args=cli_args, use_global_arguments=False)
    factory.__name__ = component
    return factory


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE)
        return 0 if argv else 2
    intra_process = argv[0] == INTRA_PROCESS_FLAG
    try:
        segments = parse_segments(argv[1:] if intra_process else argv)
    except ValueError as err:
        print(f"container: {err}\n{USAGE}", file=sys.stderr)
        return 2
    return run_nodes([node_factory(c, args) for c, args in segments], args=[],
                     intra_process=intra_process)


if __name__ == "__main__":
    sys.exit(main())
