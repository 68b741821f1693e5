"""The lockstep protocol (msgs_schema.lockstep) on sequences of states and references, without
ROS: in order, reordered, duplicated, flooded, reset; and the integer-nanosecond stamps."""
from __future__ import annotations

import pytest

from msgs_schema.lockstep import Lockstep, ns_seconds, seconds_ns, time_msg_ns

MS = 1_000_000  # 1 ms in ns


def run(sequence, lockstep=None, delivered=True):
    """Feed ("s" | "r", stamp) events; answer each pair as the node does. Returns the
    answered stamps, the resends and the restarts in order."""
    lockstep = lockstep or Lockstep()
    log = []
    for kind, stamp in sequence:
        d = lockstep.state(stamp, f"q{stamp}") if kind == "s" else \
            lockstep.reference(stamp, f"r{stamp}")
        if d.restart:
            log.append(("restart", stamp))
        if d.resend:
            log.append(("resend", lockstep.last))
            lockstep.resent(delivered)
        if d.step is not None:
            assert d.step.state == f"q{d.step.stamp}" and d.step.reference == f"r{d.step.stamp}"
            log.append(("step", d.step.stamp))
            lockstep.answered(d.step.stamp, delivered)
    return log, lockstep


def test_in_order_and_reordered_pairs_step_once_per_stamp():
    in_order = [(k, t * MS) for t in range(4) for k in "sr"]
    reordered = [("r", 0), ("s", 0), ("r", MS), ("r", 2 * MS), ("s", MS), ("s", 2 * MS)]
    assert run(in_order)[0] == [("step", t * MS) for t in range(4)]
    assert run(reordered)[0] == [("step", 0), ("step", MS), ("step", 2 * MS)]


def test_a_reannounced_state_is_answered_again_only_while_undelivered():
    seq = [("s", 0), ("r", 0), ("s", 0), ("r", 0), ("s", 0)]
    log, lockstep = run(seq, delivered=True)
    assert log == [("step", 0)] and lockstep.repeated == 2      # delivered: never doubled
    log, lockstep = run(seq, delivered=False)                    # no subscriber matched yet
    assert log == [("step", 0), ("resend", 0), ("resend", 0)]
    lockstep.resent(True)
    assert not lockstep.state(0, "q0").resend                   # delivered now: no more copies


def test_older_waiting_inputs_go_once_a_later_stamp_is_answered():
    log, lockstep = run([("s", 0), ("s", MS), ("r", MS)])
    assert log == [("step", MS)] and lockstep.waiting == (0, 0)  # the state of 0 went
    log, lockstep = run([("r", 0)], lockstep)                    # late: waits, never pairs
    assert log == [] and lockstep.waiting == (0, 1)
    log, lockstep = run([("s", 2 * MS), ("r", 2 * MS)], lockstep)
    assert log == [("step", 2 * MS)] and lockstep.waiting == (0, 0)


def test_a_flood_of_stray_references_never_evicts_the_awaited_one():
    evicted = []
    lockstep = Lockstep(buffered=4, evicted=evicted.append)
    seq = [("r", 5 * MS), ("s", 5 * MS - MS)] + [("r", (1000 + k) * MS) for k in range(10)]
    log, _ = run(seq + [("s", 5 * MS)], lockstep)
    assert log == [("step", 5 * MS)]
    assert len(evicted) == 7 and all("farthest" in reason for reason in evicted)


def test_a_flood_of_states_keeps_the_newest():
    evicted = []
    lockstep = Lockstep(buffered=3, evicted=evicted.append)
    log, _ = run([("s", t * MS) for t in range(6)] + [("r", 0), ("r", 5 * MS)], lockstep)
    assert log == [("step", 5 * MS)] and len(evicted) == 3       # 0, 1, 2 went, 0's ref waits


def test_a_fresh_matcher_joins_a_running_realtime_loop():
    """A controller started (or restarted) while a realtime plant runs at 5 ms: it takes the
    stream mid-way, states from a depth-1 queue (latest_state_only skips some), each reference
    published with the state before it (publish_ahead) or with its own state. It answers every
    state whose reference came, from the first one on, with nothing left waiting."""
    t0 = 123_456 * 5 * MS
    seq = [("r", t0 + 5 * MS)]  # the ahead reference of a state taken before the start
    for k in range(1, 200):
        t = t0 + 5 * k * MS
        if k % 7:  # every 7th state skipped (the queue kept only a newer one)
            seq.append(("s", t))
        seq.append(("r", t + 5 * MS))  # its successor's reference, published ahead
    log, lockstep = run(seq)
    answered = [stamp for kind, stamp in log if kind == "step"]
    assert answered == [t0 + 5 * k * MS for k in range(1, 200) if k % 7]
    assert lockstep.restarts == 0 and lockstep.waiting == (0, 1)  # the next one's reference


def test_an_earlier_stamp_restarts_and_drops_the_other_references():
    seq = [("s", 0), ("r", 0), ("s", MS), ("r", MS), ("r", 2 * MS), ("s", 0)]
    log, lockstep = run(seq)
    assert log == [("step", 0), ("step", MS), ("restart", 0)]
    assert lockstep.restarts == 1 and lockstep.last is None and lockstep.waiting == (1, 0)
    log, lockstep = run([("r", 0), ("s", MS), ("r", MS)], lockstep)   # goes on from the reset
    assert log == [("step", 0), ("step", MS)]


def test_restart_keeps_a_reference_of_the_reset_stamp_that_came_first():
    log, _ = run([("s", 0), ("r", 0), ("s", MS), ("r", MS), ("r", 0), ("s", 0)])
    assert log == [("step", 0), ("step", MS), ("restart", 0), ("step", 0)]


@pytest.mark.parametrize("seconds", [0.0, 0.001, 0.1 + 0.2, 3.0, 123.456789123, 9999.999999999])
def test_integer_nanosecond_stamps_round_trip(seconds):
    class Time:
        sec, nanosec = divmod(seconds_ns(seconds), 1_000_000_000)
    ns = time_msg_ns(Time)
    assert seconds_ns(ns_seconds(ns)) == ns
    assert ns_seconds(ns) == Time.sec + Time.nanosec * 1e-9     # as layouts.stamp_seconds


def test_buffered_must_be_positive():
    with pytest.raises(ValueError, match="buffered"):
        Lockstep(buffered=0)
