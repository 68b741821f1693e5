"""precompile: every compiled kernel of the project (numba ``@njit(cache=True)``: the laws',
estimators', regressor's, plant step's and references') compiled once into numba's on-disk
cache, so that no node, study worker or test compiles on its first step.

``scripts/setup.sh`` runs it whenever a kernel's source changes (a fresh clone compiles once,
about 30-45 s on the 2-core VM; later processes load the kernels from the cache). Kernels are
typed by argument types, not sizes: each law built once on a robot whose default gains it
accepts, one plant step, one sample of each compiled reference and two steps of the in-process
runner cover every robot.
"""
from __future__ import annotations

import sys
import time

import numpy as np

ROBOTS = ("arm3", "tr_robot", "xy_table")
REFERENCES = ({"trajectory": "tr_circle", "model": "tr_robot"},
              {"trajectory": "xy_circle", "model": "xy_table"},
              {"trajectory": "fourier", "model": "arm3"})


def main() -> int:
    from plant_sim_ros import step_kernels
    from trajectory_ros.generators import Schedule

    from .build import LAWS, GainsRefused, build_law, build_plant
    from .runner import run_closed_loop

    start = time.monotonic()
    for name in LAWS:
        for robot in ROBOTS:
            try:
                build_law({"controller": name, "model": robot})  # warms the law's kernels
                break
            except (GainsRefused, ValueError):
                continue  # the defaults are outside this robot's sampled-data limit
        else:
            print(f"precompile: no robot takes {name}'s default gains", file=sys.stderr)
            return 1
    step_kernels.warm_up()
    for values in REFERENCES:
        Schedule.from_parameters(values)  # compiles (or loads) at construction
    # the in-process runner's own state read, on two steps of the TR-robot
    run_closed_loop(build_plant({"model": "tr_robot"}),
                    build_law({"controller": "composite", "model": "tr_robot"}),
                    Schedule.from_parameters(REFERENCES[0]), 0.002)
    print(f"precompile: kernels ready in {time.monotonic() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
