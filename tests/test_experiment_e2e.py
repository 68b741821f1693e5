"""End to end (in the namespace): an experiment script of scripts/experiments/lib.sh starts the
five nodes as `ros2 run` does, records a rosbag2 bag, changes a gain mid-run with
scripts/param.sh, and analyses the bags; the test checks the bag and the summary against its
own reading of the bag."""
import json
import re
import subprocess
from pathlib import Path
from typing import Optional

import numpy as np
import pytest

from adaptive_control_ros.recording.bag_reader import pair_by_stamp, read_bag
from msgs_schema import topics
from msgs_schema.testing import require_isolated_network

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
DURATION = 1.0
STEPS = int(DURATION / 0.001)
SET_AT = 0.4
"""Sim time of the mid-run retune (the plant pauses there until kd is set)."""

SCRIPT = """#!/usr/bin/env bash
source "{root}/scripts/experiments/lib.sh"
experiment_init e2e --out "{out}" --no-isolation
PLANT=(--params-file "$CONFIG_PLANT/tr_robot.yaml")
TRAJECTORY=(--params-file "$CONFIG_TRAJ/tr_circle.yaml")
CONTROLLER=(--params-file "$CONFIG_CTRL/tr_computed_torque.yaml" -p "a0:=[2.5, 1.25, 1.1666666666666667]")
run_case fixed {duration}
COMPOSED=1  # the same case with the loop nodes in one container process: intra-process
run_case composed {duration}
INTRA_PROCESS=0  # ... and through the middleware
run_case composed_dds {duration}
COMPOSED=0
SET_AT=({set_at} /controller kd "[400.0, 400.0]")
run_case retuned {duration}
analyze_cases "fixed retuned" --windows 0:0.4 0.4:
"""


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    require_isolated_network()  # already isolated: the script runs with --no-isolation
    out = tmp_path_factory.mktemp("e2e") / "out"
    script = out.parent / "e2e.sh"
    script.write_text(SCRIPT.format(root=ROOT, out=out, duration=DURATION, set_at=SET_AT))
    done = subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return out


def test_bag_holds_every_topic_and_one_message_per_step(experiment):
    for case in ("fixed", "retuned", "composed", "composed_dds"):
        bag = read_bag(experiment / case / "bag")
        counts = bag.counts
        status = bag.arrays(topics.PLANT_STATUS).fields
        assert status["steps"][-1, 0] == STEPS  # the plant's own count, published at its end
        # a state the plant re-announced (no command for resend_period under load) is a second
        # /joint_states and /reference message of the same stamp, counted by the plant
        reannounced = int(status["reannounced"][-1, 0])
        for topic in (topics.CLOCK, topics.CONTROLLER_STATE):
            assert counts[topic] == STEPS + 1, (case, topic, counts[topic])
        assert counts[topics.JOINT_STATES] == STEPS + 1 + reannounced, (case, counts)
        # one reference per state, published ahead, and the one after the final state
        assert counts[topics.REFERENCE] == STEPS + 2 + reannounced, (case, counts)
        assert counts[topics.EFFORT_COMMANDS] >= STEPS + 1
        # the recorder's snapshot of every other node's parameters
        snapshots = {e.node for e in bag.parameter_events() if e.kind == "new"}
        # (param.sh's client too when it lived long enough to be snapshotted: a slow machine;
        # wait_sim_time and the status line's sim_status when the recorder matched their
        # /parameter_events publishers before they declared use_sim_time)
        assert {"/plant", "/trajectory", "/controller"} <= snapshots
        assert snapshots <= {"/plant", "/trajectory", "/controller", "/param_client",
                             "/sim_status"}, snapshots
        # ... each whole before the first state: the recorder held /joint_states, and with it
        # the plant's start gate, until it had them (expect_parameters), composed too
        first_state = bag.decoded(topics.JOINT_STATES)[0][0]
        for node in ("/plant", "/trajectory", "/controller"):
            declared = [e for e in bag.parameter_events() if e.node == node and e.kind == "new"]
            assert {e.name for e in declared if e.log_time < first_state} == {
                e.name for e in declared}, (case, node)
        js = bag.joint_states()
        assert np.all(np.diff(js.t) >= 0)
        np.testing.assert_allclose(np.unique(js.t), np.arange(STEPS + 1) * 1e-3, atol=1e-12)


def _deliveries(case_dir: Path) -> Optional[dict]:
    """The container's closing ``intra-process deliveries: TOPIC N, ...`` line as a dict."""
    found = re.search(r"intra-process deliveries: (.*)",
                      (case_dir / "logs" / "container.log").read_text())
    if found is None:
        return None
    return {topic: int(n) for topic, n in (item.rsplit(" ", 1)
                                           for item in found.group(1).split(", "))}


def test_composed_messages_reach_each_subscriber_in_the_process_once(experiment):
    """Intra-process: every state reached the trajectory and the controller, every reference
    the controller and every command the plant, each exactly once (the recorder's bag counts
    what was published); through the middleware, nothing went that way."""
    counts = read_bag(experiment / "composed" / "bag").counts
    delivered = _deliveries(experiment / "composed")
    assert delivered is not None
    assert delivered[topics.JOINT_STATES] == 2 * counts[topics.JOINT_STATES]
    assert delivered[topics.REFERENCE] == counts[topics.REFERENCE]
    assert delivered[topics.EFFORT_COMMANDS] == counts[topics.EFFORT_COMMANDS]
    assert _deliveries(experiment / "composed_dds") is None


def test_summary_equals_what_the_bag_gives(experiment):
    summary = json.loads((experiment / "summary.json").read_text())
    for case in ("fixed", "retuned"):
        run = summary["runs"][case]
        bag = read_bag(experiment / case / "bag")
        js, ref = bag.joint_states(), bag.arrays(topics.REFERENCE)
        i, j = pair_by_stamp(js.t, ref.t)
        error = js.position[i] - ref.fields["position"][j]
        t = js.t[i]
        for window in run["windows"]:
            end = np.inf if window["end"] is None else window["end"]
            keep = (t >= window["start"]) & (t < end)
            rms = np.sqrt(np.mean(error[keep] ** 2, axis=0))
            np.testing.assert_allclose(window["position_error"]["rms"], rms, rtol=1e-12)
            np.testing.assert_allclose(window["position_error"]["max"],
                                       np.abs(error[keep]).max(axis=0), rtol=1e-12)
        # one state per step, and a second copy of each the plant re-announced (it counts them)
        reannounced = int(bag.arrays(topics.PLANT_STATUS).fields["reannounced"][-1, 0])
        assert run["message_counts"][topics.JOINT_STATES] == STEPS + 1 + reannounced
        # every setting of the run is in the bag: the controller's parameters as declared
        assert run["initial_parameters"]["/controller"]["kd"] == [100.0, 100.0]
        assert run["initial_parameters"]["/plant"]["model"] == "tr_robot"


def test_mid_run_param_set_is_in_the_bag_and_changes_the_efforts_after_it(experiment):
    summary = json.loads((experiment / "summary.json").read_text())
    changes = [c for c in summary["runs"]["retuned"]["parameter_changes"] if c["name"] == "kd"]
    assert len(changes) == 1 and changes[0]["value"] == [400.0, 400.0]
    # the event's sim time is that of the last state the recorder had when it came: the plant
    # held the state of SET_AT unpublished while kd was set, so the last one is the step before
    t_change = changes[0]["time"]
    assert t_change == pytest.approx(SET_AT - 0.001, abs=1e-9), t_change
    fixed = read_bag(experiment / "fixed" / "bag").arrays(topics.CONTROLLER_STATE)
    retuned = read_bag(experiment / "retuned" / "bag").arrays(topics.CONTROLLER_STATE)
    np.testing.assert_array_equal(fixed.t, retuned.t)
    # lockstep runs are deterministic: identical efforts before SET_AT, and from the state of
    # SET_AT on the new kd, whatever the machine's speed
    before, at = fixed.t < SET_AT - 1e-9, int(np.argmin(np.abs(fixed.t - SET_AT)))
    np.testing.assert_array_equal(fixed.fields["effort"][before], retuned.fields["effort"][before])
    assert not np.array_equal(fixed.fields["effort"][at], retuned.fields["effort"][at])
    assert np.abs(fixed.fields["effort"][at:] - retuned.fields["effort"][at:]).max() > 1e-3


def _by_stamp(t, *columns):
    """Rows of ``columns`` at each stamp once (a re-announced state repeats its stamp)."""
    _, first = np.unique(t, return_index=True)
    return [np.asarray(c)[first] for c in (t, *columns)]


@pytest.mark.parametrize("case", ["composed", "composed_dds"])
def test_composed_run_equals_the_separate_processes_bit_for_bit(experiment, case):
    """--composed (trajectory, controller and plant in one container process; their messages
    to each other intra-process, or through the middleware) against one process per node, same
    case: every loop value in the bags identical to the bit."""
    separate, composed = (read_bag(experiment / name / "bag") for name in ("fixed", case))
    a, b = separate.joint_states(), composed.joint_states()
    for x, y in zip(_by_stamp(a.t, a.position, a.velocity, a.effort),
                    _by_stamp(b.t, b.position, b.velocity, b.effort)):
        np.testing.assert_array_equal(x, y)
    for topic in (topics.REFERENCE, topics.CONTROLLER_STATE, topics.EFFORT_COMMANDS):
        x, y = separate.arrays(topic), composed.arrays(topic)
        assert x.fields.keys() == y.fields.keys(), topic
        for label in x.fields:
            if topic == topics.EFFORT_COMMANDS:  # no stamp: in order, one per answered state
                np.testing.assert_array_equal(x.fields[label][:STEPS + 1],
                                              y.fields[label][:STEPS + 1], err_msg=topic)
            else:
                np.testing.assert_array_equal(*(_by_stamp(z.t, z.fields[label])[1] for z in (x, y)),
                                              err_msg=f"{topic} {label}")
    # the recorder saw the same graph: every node's parameters, from one process or four
    for bag in (separate, composed):
        assert {"/plant", "/trajectory", "/controller"} <= {
            e.node for e in bag.parameter_events() if e.kind == "new"}
