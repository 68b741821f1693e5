"""A bag read into numpy: the joint states, the references and the controller's state of a run
recorded by bag_recorder (rosbag2, MCAP storage), paired by stamp.

    python examples/read_a_bag.py BAG

e.g. a case's bag of `scripts/demo.sh` (results/report_tr_equivalent/<case>/bag). Prints the
topics, the number of samples, the RMS of q - q_d per joint from the paired joint states and
references, and the last parameter estimate the controller published. docs/recording_analysis.md
has the topics' layouts; ``analyze`` (scripts/analyze.sh) makes the figures and summary.json.
"""
from __future__ import annotations

import argparse

import numpy as np

from adaptive_control_ros.recording.bag_reader import pair_by_stamp, read_bag
from msgs_schema import topics


def tracking(bag_path) -> dict:
    """The run's arrays: t (s), q, q_d (rows = samples paired by stamp), the RMS of q - q_d per
    joint, and /controller/state's fields if the bag has them."""
    bag = read_bag(bag_path)
    states = bag.joint_states()  # sensor_msgs/JointState: t, names, position, velocity, effort
    reference = bag.arrays(topics.REFERENCE)  # the labelled Float64MultiArray layout's fields
    i, j = pair_by_stamp(states.t, reference.t)
    n = reference.fields["position"].shape[1]  # the law's joints come first in the state
    q, q_d = states.position[i, :n], reference.fields["position"][j]
    out = {"topics": dict(bag.counts), "names": states.names[:n], "t": states.t[i], "q": q,
           "q_d": q_d, "rms": np.sqrt(np.mean((q - q_d) ** 2, axis=0))}
    if topics.CONTROLLER_STATE in bag.types:
        out["controller_state"] = bag.arrays(topics.CONTROLLER_STATE).fields
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="a rosbag2 directory")
    run = tracking(parser.parse_args().bag)
    for topic, count in sorted(run["topics"].items()):
        print(f"{topic}: {count} messages")
    print(f"{len(run['t'])} states paired with their reference, t = {run['t'][0]:g} .. "
          f"{run['t'][-1]:g} s")
    print("RMS of q - q_d per joint:",
          ", ".join(f"{name} {value:.9g}" for name, value in zip(run["names"], run["rms"])))
    if "controller_state" in run:
        print("last parameter estimate:",
              np.array2string(run["controller_state"]["parameter_estimate"][-1], precision=4))


if __name__ == "__main__":
    main()
