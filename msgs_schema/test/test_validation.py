"""JointStateReader picks joints by name and refuses malformed states with the reason;
DropCounter counts every drop and logs at most once per period."""
import numpy as np
import pytest
from sensor_msgs.msg import JointState

from msgs_schema.layouts import SchemaError
from msgs_schema.validation import DropCounter, JointStateReader


def state(names, position, velocity=(), effort=()):
    return JointState(name=list(names), position=list(position), velocity=list(velocity),
                      effort=list(effort))


def test_reader_picks_joints_by_name_into_its_buffers():
    reader = JointStateReader(["x", "phi"], ("position", "velocity"), optional=("effort",))
    values = reader.read(state(["phi", "extra", "x"], [1.0, 9.0, 2.0], [3.0, 9.0, 4.0]))
    np.testing.assert_array_equal(values["position"], [2.0, 1.0])
    np.testing.assert_array_equal(values["velocity"], [4.0, 3.0])
    np.testing.assert_array_equal(values["effort"], [0.0, 0.0])  # optional, empty
    buffer = values["position"]
    again = reader.read(state(["x", "phi"], [5.0, 6.0], [0.0, 0.0], [7.0, 8.0]))
    assert again["position"] is buffer  # refilled, not reallocated
    np.testing.assert_array_equal(again["position"], [5.0, 6.0])
    np.testing.assert_array_equal(again["effort"], [7.0, 8.0])


def test_reader_checks_only_its_own_joints():
    """A bad value of a joint the node does not read is no reason to drop the state; one of
    its own joints is, wherever the joint sits in the message."""
    reader = JointStateReader(["x", "phi"], ("position",))
    values = reader.read(state(["phi", "extra", "x"], [1.0, np.nan, 2.0]))
    np.testing.assert_array_equal(values["position"], [2.0, 1.0])
    with pytest.raises(SchemaError, match=r"position holds a non-finite value \(inf\)"):
        reader.read(state(["phi", "extra", "x"], [np.inf, 0.0, 2.0]))
    np.testing.assert_array_equal(values["position"], [2.0, 1.0])  # the refused state left no trace


@pytest.mark.parametrize("msg, reason", [
    (state(["x"], [0.0], [0.0]), r"lack \['phi'\]"),
    (state([], [], []), r"lack \['x', 'phi'\]"),
    (state(["x", "phi", "x"], [0, 0, 0], [0, 0, 0]), "repeat"),
    (state(["x", "phi"], [0.0], [0.0, 0.0]), "position has 1 values for 2 names"),
    (state(["x", "phi"], [0.0, 0.0], []), "velocity has 0 values for 2 names"),
    (state(["x", "phi"], [0.0, 0.0], [0.0, 0.0], [1.0]), "effort has 1 values"),
    (state(["x", "phi"], [np.nan, 0.0], [0.0, 0.0]), r"position holds a non-finite value \(nan\)"),
    (state(["x", "phi"], [0.0, 0.0], [0.0, -np.inf]), r"velocity holds a non-finite value \(-inf\)"),
    (state(["x", "phi"], [1e300, 0.0], [0.0, 0.0]), r"position holds 1e\+300, beyond \+-1e\+06"),
    (state(["x", "phi"], [0.0, 0.0], [0.0, 0.0], [0.0, 2e6]), "effort holds 2e\\+06"),
])
def test_reader_refuses_with_the_reason(msg, reason):
    reader = JointStateReader(["x", "phi"], ("position", "velocity"), optional=("effort",))
    with pytest.raises(SchemaError, match=reason):
        reader.read(msg)
    # and reads a good state right after
    np.testing.assert_array_equal(reader.read(state(["x", "phi"], [1, 2], [3, 4]))["position"], [1, 2])


def test_drop_counter_counts_all_and_logs_once_per_period():
    lines, now = [], [0.0]
    counter = DropCounter(lines.append, "joint states", period=2.0, clock=lambda: now[0])
    for k in range(1000):
        now[0] = k * 0.001  # 1000 drops in one second
        counter.drop(f"reason {k % 7}")
    assert counter.count == 1000
    assert lines == ["1 joint states dropped (1 since the last report): 1 x reason 0"]
    now[0] = 2.5
    counter.drop("late")
    # reasons 1..6 came 143, 143, 143, 143, 143, 142 times, reason 0 142 more times after the
    # first report; the five most frequent shown, the rest summed
    assert lines[-1] == ("1001 joint states dropped (1000 since the last report): 143 x reason 1; "
                         "143 x reason 2; 143 x reason 3; 143 x reason 4; 143 x reason 5; "
                         "285 x 3 other reasons")
    counter.flush()  # nothing new: no line
    assert len(lines) == 2
    counter.drop("one more")  # within the period: counted, not logged
    assert len(lines) == 2 and counter.count == 1002
    counter.flush()
    assert lines[-1] == "1002 joint states dropped (1 since the last report): 1 x one more"


def test_drop_counter_keeps_a_bounded_number_of_reasons():
    lines = []
    counter = DropCounter(lines.append, "references", period=10.0, clock=lambda: 0.0)
    for k in range(1000):
        counter.drop(f"stamp {k}")  # every reason new: a malformed flood
    assert len(counter._reasons) == DropCounter.KEPT_REASONS + 1
    counter.flush()
    assert lines[-1].startswith("1000 references dropped (999 since the last report): "
                                "935 x reasons beyond the first 64; 1 x stamp 1;")


def test_drop_counter_report_carries_its_context_at_report_time():
    lines, received = [], [0]
    counter = DropCounter(lines.append, "unmatched", period=10.0, clock=lambda: 0.0,
                          context=lambda: f"{received[0]} references received")
    counter.drop("buffer full")
    received[0] = 7
    counter.drop("buffer full")
    counter.flush()
    assert lines == ["1 unmatched dropped (1 since the last report): 1 x buffer full "
                     "(0 references received)",
                     "2 unmatched dropped (1 since the last report): 1 x buffer full "
                     "(7 references received)"]
